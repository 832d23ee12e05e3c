//! `.msg` definitions parsed into schemas, and the concatenated form rosbag2 stores in bags.

use crate::TypeName;
use std::collections::BTreeMap;

/// What can go wrong with a definition.
#[derive(Debug, thiserror::Error)]
pub enum SchemaError {
    /// A type name that is not `pkg/msg/Type`, `pkg/action/Type` or `pkg/Type`.
    #[error("bad message type name '{0}' (expected pkg/msg/Type or pkg/action/Type)")]
    BadTypeName(String),
    /// A line of a `.msg` text that does not parse.
    #[error("{type_name}: cannot parse definition line '{line}': {why}")]
    BadLine {
        type_name: String,
        line: String,
        why: String,
    },
    /// A type the schema set has no definition for.
    #[error("no definition known for message type '{0}'")]
    Unknown(String),
}

/// A primitive ROS 2 field type.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Primitive {
    Bool,
    Byte,
    Char,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Float32,
    Float64,
}

impl Primitive {
    fn parse(s: &str) -> Option<Primitive> {
        use Primitive::*;
        Some(match s {
            "bool" => Bool,
            "byte" => Byte,
            "char" => Char,
            "int8" => Int8,
            "uint8" => UInt8,
            "int16" => Int16,
            "uint16" => UInt16,
            "int32" => Int32,
            "uint32" => UInt32,
            "int64" => Int64,
            "uint64" => UInt64,
            "float32" => Float32,
            "float64" => Float64,
            _ => return None,
        })
    }

    /// Size in bytes on the wire, which is also its CDR alignment.
    pub fn size(self) -> usize {
        use Primitive::*;
        match self {
            Bool | Byte | Char | Int8 | UInt8 => 1,
            Int16 | UInt16 => 2,
            Int32 | UInt32 | Float32 => 4,
            Int64 | UInt64 | Float64 => 8,
        }
    }
}

/// The type of one element (a field, or an array's element).
#[derive(Debug, Clone, PartialEq)]
pub enum ElementType {
    Primitive(Primitive),
    /// A string, optionally bounded (`string<=N`).
    String(Option<usize>),
    /// A nested message.
    Message(TypeName),
}

/// How many elements a field holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Multiplicity {
    Single,
    /// `T[N]`: exactly N, no length on the wire.
    Fixed(usize),
    /// `T[<=N]`: up to N, length on the wire.
    Bounded(usize),
    /// `T[]`: any number, length on the wire.
    Unbounded,
}

/// One field of a message.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: String,
    pub element: ElementType,
    pub multiplicity: Multiplicity,
    /// The default value written in the definition, as YAML text (e.g. `1`, `[0, 0]`).
    pub default: Option<String>,
}

/// A parsed message definition.
#[derive(Debug, Clone, PartialEq)]
pub struct MessageSchema {
    pub type_name: TypeName,
    pub fields: Vec<Field>,
}

impl MessageSchema {
    /// Parses one `.msg` text; relative type names resolve against `type_name`'s package.
    pub fn parse(type_name: &TypeName, text: &str) -> Result<MessageSchema, SchemaError> {
        let mut fields = Vec::new();
        for raw in text.lines() {
            let line = strip_comment(raw).trim();
            if line.is_empty() {
                continue;
            }
            let bad = |why: &str| SchemaError::BadLine {
                type_name: type_name.to_string(),
                line: raw.to_string(),
                why: why.to_string(),
            };
            let (ty, rest) = line
                .split_once(char::is_whitespace)
                .ok_or_else(|| bad("no field name"))?;
            let rest = rest.trim();
            // Constants (`int32 FOO=1`) are not part of the wire format.
            let name_end = rest
                .find(|c: char| c.is_whitespace() || c == '=')
                .unwrap_or(rest.len());
            if rest[name_end..].trim_start().starts_with('=') {
                continue;
            }
            let name = &rest[..name_end];
            let default = rest[name_end..].trim();
            if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                return Err(bad("bad field name"));
            }
            let (base, multiplicity) =
                parse_multiplicity(ty).ok_or_else(|| bad("bad array suffix"))?;
            let element =
                parse_element(type_name, base).ok_or_else(|| bad("unknown field type"))?;
            fields.push(Field {
                name: name.to_string(),
                element,
                multiplicity,
                default: (!default.is_empty()).then(|| default.to_string()),
            });
        }
        Ok(MessageSchema {
            type_name: type_name.clone(),
            fields,
        })
    }
}

fn strip_comment(line: &str) -> &str {
    // A '#' inside a quoted string default is not a comment.
    let mut quote = None;
    for (i, c) in line.char_indices() {
        match (c, quote) {
            ('"' | '\'', None) => quote = Some(c),
            (q, Some(open)) if q == open => quote = None,
            ('#', None) => return &line[..i],
            _ => {}
        }
    }
    line
}

fn parse_multiplicity(ty: &str) -> Option<(&str, Multiplicity)> {
    let Some(open) = ty.find('[') else {
        return Some((ty, Multiplicity::Single));
    };
    let inner = ty[open + 1..].strip_suffix(']')?;
    let m = if inner.is_empty() {
        Multiplicity::Unbounded
    } else if let Some(n) = inner.strip_prefix("<=") {
        Multiplicity::Bounded(n.parse().ok()?)
    } else {
        Multiplicity::Fixed(inner.parse().ok()?)
    };
    Some((&ty[..open], m))
}

fn parse_element(owner: &TypeName, base: &str) -> Option<ElementType> {
    if let Some(p) = Primitive::parse(base) {
        return Some(ElementType::Primitive(p));
    }
    if base == "string" {
        return Some(ElementType::String(None));
    }
    if let Some(n) = base.strip_prefix("string<=") {
        return Some(ElementType::String(Some(n.parse().ok()?)));
    }
    if base.contains('/') {
        return TypeName::parse(base).ok().map(ElementType::Message);
    }
    if base.chars().next()?.is_ascii_uppercase() {
        // A relative name is a message of the owner's package (also inside an action).
        return Some(ElementType::Message(TypeName::msg(&owner.package, base)));
    }
    None
}

/// A closed set of schemas: a message type and everything it refers to.
#[derive(Debug, Clone, Default)]
pub struct SchemaSet {
    schemas: BTreeMap<TypeName, MessageSchema>,
}

/// The line rosbag2 writes between concatenated definitions.
const SEPARATOR: &str =
    "================================================================================";

impl SchemaSet {
    /// The schema of a type the project knows, with its dependencies.
    pub fn builtin(type_name: &str) -> Result<SchemaSet, SchemaError> {
        let root = TypeName::parse(type_name)?;
        let mut set = SchemaSet::default();
        set.add_builtin(&root)?;
        Ok(set)
    }

    fn add_builtin(&mut self, name: &TypeName) -> Result<(), SchemaError> {
        if self.schemas.contains_key(name) {
            return Ok(());
        }
        let text = crate::definitions::lookup(&name.to_string())
            .ok_or_else(|| SchemaError::Unknown(name.to_string()))?;
        let schema = MessageSchema::parse(name, &text)?;
        let nested: Vec<TypeName> = schema.nested_types().cloned().collect();
        self.schemas.insert(name.clone(), schema);
        for n in nested {
            self.add_builtin(&n)?;
        }
        Ok(())
    }

    /// Parses the concatenated definition a bag stores for `type_name` (schema encoding
    /// `ros2msg`): the type's own text, then `=`-lines and `MSG: pkg/Type` sections.
    pub fn from_concatenated(type_name: &str, text: &str) -> Result<SchemaSet, SchemaError> {
        let root = TypeName::parse(type_name)?;
        let mut set = SchemaSet::default();
        let mut current = root.clone();
        let mut body = String::new();
        let flush = |name: &TypeName, body: &mut String, set: &mut SchemaSet| {
            let schema = MessageSchema::parse(name, body)?;
            set.schemas.entry(name.clone()).or_insert(schema);
            body.clear();
            Ok::<(), SchemaError>(())
        };
        let mut lines = text.lines().peekable();
        while let Some(line) = lines.next() {
            if line.trim() == SEPARATOR {
                flush(&current, &mut body, &mut set)?;
                let header = lines.next().unwrap_or_default().trim();
                let name = header
                    .strip_prefix("MSG:")
                    .ok_or_else(|| SchemaError::BadTypeName(header.to_string()))?;
                current = TypeName::parse(name.trim())?;
            } else {
                body.push_str(line);
                body.push('\n');
            }
        }
        flush(&current, &mut body, &mut set)?;
        // Every referenced type must be present, or decoding would fail half-way.
        for schema in set.schemas.values() {
            for n in schema.nested_types() {
                if !set.schemas.contains_key(n) {
                    return Err(SchemaError::Unknown(n.to_string()));
                }
            }
        }
        Ok(set)
    }

    /// The schema of one type in the set.
    pub fn get(&self, name: &TypeName) -> Result<&MessageSchema, SchemaError> {
        self.schemas
            .get(name)
            .ok_or_else(|| SchemaError::Unknown(name.to_string()))
    }
}

impl MessageSchema {
    /// The message types this one's fields refer to, in field order.
    pub fn nested_types(&self) -> impl Iterator<Item = &TypeName> {
        self.fields.iter().filter_map(|f| match &f.element {
            ElementType::Message(n) => Some(n),
            _ => None,
        })
    }
}

/// A type's name in a `MSG:` line: `pkg/Type` for a message, as rosbag2 writes it; the full
/// `pkg/action/Type` for an action's part, which the short form would call a message.
fn bag_type_name(name: &TypeName) -> String {
    match name.interface {
        crate::Interface::Msg => format!("{}/{}", name.package, name.name),
        crate::Interface::Action => name.to_string(),
    }
}

/// The definition of a known type concatenated with its dependencies, as rosbag2 stores it
/// (dependencies depth-first in order of first use, each after a line of 80 `=` and a
/// `MSG: pkg/Type` header).
pub fn concatenated_definition(type_name: &str) -> Result<String, SchemaError> {
    let root = TypeName::parse(type_name)?;
    let text = crate::definitions::lookup(type_name)
        .ok_or_else(|| SchemaError::Unknown(type_name.into()))?;
    let mut out = text.trim_end().to_string();
    out.push('\n');
    let mut seen = vec![root.clone()];
    let mut stack: Vec<TypeName> = MessageSchema::parse(&root, &text)?
        .nested_types()
        .cloned()
        .collect();
    stack.reverse();
    while let Some(name) = stack.pop() {
        if seen.contains(&name) {
            continue;
        }
        let text = crate::definitions::lookup(&name.to_string())
            .ok_or_else(|| SchemaError::Unknown(name.to_string()))?;
        out.push_str(SEPARATOR);
        out.push_str(&format!("\nMSG: {}\n", bag_type_name(&name)));
        out.push_str(text.trim_end());
        out.push('\n');
        let mut nested: Vec<TypeName> = MessageSchema::parse(&name, &text)?
            .nested_types()
            .cloned()
            .collect();
        nested.reverse();
        stack.extend(nested);
        seen.push(name);
    }
    Ok(out)
}
