//! Schema-driven CDR: decode any message to a YAML value and encode YAML to CDR, given
//! only its `.msg` definition. This is what lets `wia topic echo/pub` and `wia bag` handle
//! types without Rust structs, and what checks our Rust structs against the definitions.
//!
//! Wire format: the 4-byte encapsulation header (`00 01 00 00` for little-endian CDR, the
//! one ROS 2 writes; `00 00 00 00` big-endian is read too), then plain (XCDR1) CDR: each
//! primitive aligned to its size relative to the start of the payload, strings as a u32
//! length that counts a terminating NUL, sequences as a u32 count, fixed arrays bare.

use crate::TypeName;
use crate::schema::{ElementType, Field, Multiplicity, Primitive, SchemaError, SchemaSet};
use serde_yaml::{Mapping, Number, Value};

/// The encapsulation header of little-endian CDR, as ROS 2 writes it.
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// What can go wrong decoding or encoding a message dynamically.
#[derive(Debug, thiserror::Error)]
pub enum DynamicError {
    #[error(transparent)]
    Schema(#[from] SchemaError),
    /// The bytes end before the message does.
    #[error("message truncated: {type_name} needs more than {len} bytes (at field '{field}')")]
    Truncated {
        type_name: String,
        field: String,
        len: usize,
    },
    /// An encapsulation this codec does not read.
    #[error("unsupported CDR encapsulation {0:02x?} (expected CDR little- or big-endian)")]
    Encapsulation([u8; 2]),
    /// A value that does not fit its field.
    #[error("field '{path}': {why}")]
    Value { path: String, why: String },
}

/// Decodes a serialized message (with its encapsulation header) to a YAML value whose
/// mappings keep the definition's field order.
pub fn decode(set: &SchemaSet, type_name: &TypeName, bytes: &[u8]) -> Result<Value, DynamicError> {
    if bytes.len() < 4 {
        return Err(DynamicError::Truncated {
            type_name: type_name.to_string(),
            field: "(encapsulation header)".into(),
            len: bytes.len(),
        });
    }
    let little_endian = match [bytes[0], bytes[1]] {
        [0x00, 0x01] => true,
        [0x00, 0x00] => false,
        other => return Err(DynamicError::Encapsulation(other)),
    };
    let mut reader = Reader {
        buf: &bytes[4..],
        pos: 0,
        little_endian,
        type_name: type_name.to_string(),
    };
    reader.message(set, type_name, "")
}

/// Encodes a YAML value as a message of `type_name`, with the little-endian encapsulation
/// header. Fields the value leaves out take their defaults, as `ros2 topic pub` does;
/// fields the type does not have are an error.
pub fn encode(
    set: &SchemaSet,
    type_name: &TypeName,
    value: &Value,
) -> Result<Vec<u8>, DynamicError> {
    let mut writer = Writer {
        buf: CDR_LE_HEADER.to_vec(),
    };
    writer.message(set, type_name, value, "")?;
    Ok(writer.buf)
}

struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    little_endian: bool,
    type_name: String,
}

impl Reader<'_> {
    fn take(&mut self, n: usize, field: &str) -> Result<&[u8], DynamicError> {
        if self.pos + n > self.buf.len() {
            return Err(DynamicError::Truncated {
                type_name: self.type_name.clone(),
                field: field.to_string(),
                len: self.buf.len() + 4,
            });
        }
        let s = &self.buf[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn align(&mut self, n: usize) {
        self.pos = self.pos.div_ceil(n) * n;
    }

    fn u32(&mut self, field: &str) -> Result<u32, DynamicError> {
        self.align(4);
        let b: [u8; 4] = self.take(4, field)?.try_into().expect("4 bytes");
        Ok(if self.little_endian {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    fn primitive(&mut self, p: Primitive, field: &str) -> Result<Value, DynamicError> {
        self.align(p.size());
        let le = self.little_endian;
        let b = self.take(p.size(), field)?;
        macro_rules! num {
            ($t:ty) => {{
                let arr = b.try_into().expect("sized");
                if le {
                    <$t>::from_le_bytes(arr)
                } else {
                    <$t>::from_be_bytes(arr)
                }
            }};
        }
        Ok(match p {
            Primitive::Bool => Value::Bool(b[0] != 0),
            Primitive::Byte | Primitive::Char | Primitive::UInt8 => Value::Number(b[0].into()),
            Primitive::Int8 => Value::Number((b[0] as i8).into()),
            Primitive::Int16 => Value::Number(num!(i16).into()),
            Primitive::UInt16 => Value::Number(num!(u16).into()),
            Primitive::Int32 => Value::Number(num!(i32).into()),
            Primitive::UInt32 => Value::Number(num!(u32).into()),
            Primitive::Int64 => Value::Number(num!(i64).into()),
            Primitive::UInt64 => Value::Number(num!(u64).into()),
            Primitive::Float32 => Value::Number(Number::from(num!(f32) as f64)),
            Primitive::Float64 => Value::Number(Number::from(num!(f64))),
        })
    }

    fn string(&mut self, bound: Option<usize>, field: &str) -> Result<Value, DynamicError> {
        let len = self.u32(field)? as usize;
        let raw = self.take(len, field)?;
        let text = raw.strip_suffix(&[0]).unwrap_or(raw);
        if let Some(max) = bound.filter(|&m| text.len() > m) {
            return Err(value_error(
                field,
                format!("string of {} bytes exceeds its bound {max}", text.len()),
            ));
        }
        let s = std::str::from_utf8(text)
            .map_err(|e| value_error(field, format!("string is not UTF-8: {e}")))?;
        Ok(Value::String(s.to_string()))
    }

    fn element(
        &mut self,
        set: &SchemaSet,
        e: &ElementType,
        path: &str,
    ) -> Result<Value, DynamicError> {
        match e {
            ElementType::Primitive(p) => self.primitive(*p, path),
            ElementType::String(bound) => self.string(*bound, path),
            ElementType::Message(t) => self.message(set, t, path),
        }
    }

    fn field(&mut self, set: &SchemaSet, f: &Field, path: &str) -> Result<Value, DynamicError> {
        let count = match f.multiplicity {
            Multiplicity::Single => return self.element(set, &f.element, path),
            Multiplicity::Fixed(n) => n,
            Multiplicity::Bounded(max) => {
                let n = self.u32(path)? as usize;
                if n > max {
                    return Err(value_error(
                        path,
                        format!("{n} elements exceed the bound {max}"),
                    ));
                }
                n
            }
            Multiplicity::Unbounded => self.u32(path)? as usize,
        };
        // A corrupt count must not make us allocate gigabytes: every element takes a byte.
        if count > self.buf.len().saturating_sub(self.pos)
            && !matches!(f.multiplicity, Multiplicity::Fixed(_))
        {
            return Err(DynamicError::Truncated {
                type_name: self.type_name.clone(),
                field: path.to_string(),
                len: self.buf.len() + 4,
            });
        }
        let mut items = Vec::with_capacity(count);
        for i in 0..count {
            items.push(self.element(set, &f.element, &format!("{path}[{i}]"))?);
        }
        Ok(Value::Sequence(items))
    }

    fn message(
        &mut self,
        set: &SchemaSet,
        t: &TypeName,
        path: &str,
    ) -> Result<Value, DynamicError> {
        let schema = set.get(t)?;
        let mut map = Mapping::new();
        for f in &schema.fields {
            let p = join(path, &f.name);
            let v = self.field(set, f, &p)?;
            map.insert(Value::String(f.name.clone()), v);
        }
        Ok(Value::Mapping(map))
    }
}

struct Writer {
    buf: Vec<u8>,
}

impl Writer {
    fn align(&mut self, n: usize) {
        // Alignment is relative to the payload, which starts after the 4-byte header.
        let pos = self.buf.len() - 4;
        let padded = pos.div_ceil(n) * n;
        self.buf.resize(padded + 4, 0);
    }

    fn u32(&mut self, v: u32) {
        self.align(4);
        self.buf.extend_from_slice(&v.to_le_bytes());
    }

    fn primitive(&mut self, p: Primitive, v: &Value, path: &str) -> Result<(), DynamicError> {
        self.align(p.size());
        macro_rules! int {
            ($t:ty) => {{
                let n = match v {
                    Value::Number(n) if n.is_i64() => <$t>::try_from(n.as_i64().expect("i64")).ok(),
                    Value::Number(n) if n.is_u64() => <$t>::try_from(n.as_u64().expect("u64")).ok(),
                    Value::Bool(b) => Some(*b as u8 as $t),
                    _ => None,
                };
                let n = n.ok_or_else(|| {
                    value_error(
                        path,
                        format!("expected {} but got {}", stringify!($t), show(v)),
                    )
                })?;
                self.buf.extend_from_slice(&n.to_le_bytes());
            }};
        }
        match p {
            Primitive::Bool => {
                let b = match v {
                    Value::Bool(b) => *b,
                    Value::Number(n) if n.as_u64() == Some(0) || n.as_u64() == Some(1) => {
                        n.as_u64() == Some(1)
                    }
                    _ => {
                        return Err(value_error(
                            path,
                            format!("expected a bool but got {}", show(v)),
                        ));
                    }
                };
                self.buf.push(b as u8);
            }
            Primitive::Byte | Primitive::Char | Primitive::UInt8 => int!(u8),
            Primitive::Int8 => int!(i8),
            Primitive::Int16 => int!(i16),
            Primitive::UInt16 => int!(u16),
            Primitive::Int32 => int!(i32),
            Primitive::UInt32 => int!(u32),
            Primitive::Int64 => int!(i64),
            Primitive::UInt64 => int!(u64),
            Primitive::Float32 | Primitive::Float64 => {
                let x = match v {
                    Value::Number(n) => n.as_f64().expect("numbers convert to f64"),
                    _ => {
                        return Err(value_error(
                            path,
                            format!("expected a number but got {}", show(v)),
                        ));
                    }
                };
                if p == Primitive::Float32 {
                    self.buf.extend_from_slice(&(x as f32).to_le_bytes());
                } else {
                    self.buf.extend_from_slice(&x.to_le_bytes());
                }
            }
        }
        Ok(())
    }

    fn element(
        &mut self,
        set: &SchemaSet,
        e: &ElementType,
        v: &Value,
        path: &str,
    ) -> Result<(), DynamicError> {
        match e {
            ElementType::Primitive(p) => self.primitive(*p, v, path),
            ElementType::String(bound) => {
                let s = match v {
                    Value::String(s) => s.as_str(),
                    _ => {
                        return Err(value_error(
                            path,
                            format!("expected a string but got {}", show(v)),
                        ));
                    }
                };
                if let Some(max) = bound.filter(|&m| s.len() > m) {
                    return Err(value_error(
                        path,
                        format!("string of {} bytes exceeds its bound {max}", s.len()),
                    ));
                }
                self.u32(s.len() as u32 + 1);
                self.buf.extend_from_slice(s.as_bytes());
                self.buf.push(0);
                Ok(())
            }
            ElementType::Message(t) => self.message(set, t, v, path),
        }
    }

    fn field(
        &mut self,
        set: &SchemaSet,
        f: &Field,
        v: &Value,
        path: &str,
    ) -> Result<(), DynamicError> {
        if f.multiplicity == Multiplicity::Single {
            return self.element(set, &f.element, v, path);
        }
        let items = match v {
            Value::Sequence(items) => items.as_slice(),
            _ => {
                return Err(value_error(
                    path,
                    format!("expected a list but got {}", show(v)),
                ));
            }
        };
        match f.multiplicity {
            Multiplicity::Fixed(n) if items.len() != n => {
                return Err(value_error(
                    path,
                    format!("expected exactly {n} elements, got {}", items.len()),
                ));
            }
            Multiplicity::Bounded(max) if items.len() > max => {
                return Err(value_error(
                    path,
                    format!("{} elements exceed the bound {max}", items.len()),
                ));
            }
            Multiplicity::Fixed(_) => {}
            _ => self.u32(items.len() as u32),
        }
        for (i, item) in items.iter().enumerate() {
            self.element(set, &f.element, item, &format!("{path}[{i}]"))?;
        }
        Ok(())
    }

    fn message(
        &mut self,
        set: &SchemaSet,
        t: &TypeName,
        v: &Value,
        path: &str,
    ) -> Result<(), DynamicError> {
        let schema = set.get(t)?;
        let empty = Mapping::new();
        let map = match v {
            Value::Mapping(m) => m,
            Value::Null => &empty,
            _ => {
                return Err(value_error(
                    path,
                    format!("expected a {t} mapping but got {}", show(v)),
                ));
            }
        };
        for key in map.keys() {
            let known = key
                .as_str()
                .is_some_and(|k| schema.fields.iter().any(|f| f.name == k));
            if !known {
                let names: Vec<&str> = schema.fields.iter().map(|f| f.name.as_str()).collect();
                return Err(value_error(
                    &join(path, &show(key)),
                    format!("{t} has no such field (fields: {})", names.join(", ")),
                ));
            }
        }
        for f in &schema.fields {
            let p = join(path, &f.name);
            match map.get(f.name.as_str()) {
                Some(v) => self.field(set, f, v, &p)?,
                None => {
                    let d = default_of(set, f, &p)?;
                    self.field(set, f, &d, &p)?
                }
            }
        }
        Ok(())
    }
}

/// The value a field takes when a message leaves it out: its declared default, or zero.
fn default_of(set: &SchemaSet, f: &Field, path: &str) -> Result<Value, DynamicError> {
    if let Some(text) = &f.default {
        return serde_yaml::from_str(text)
            .map_err(|e| value_error(path, format!("bad default '{text}': {e}")));
    }
    let one = |e: &ElementType| -> Result<Value, DynamicError> {
        Ok(match e {
            ElementType::Primitive(Primitive::Bool) => Value::Bool(false),
            ElementType::Primitive(Primitive::Float32 | Primitive::Float64) => {
                Value::Number(Number::from(0.0))
            }
            ElementType::Primitive(_) => Value::Number(0.into()),
            ElementType::String(_) => Value::String(String::new()),
            ElementType::Message(_) => Value::Null,
        })
    };
    let _ = set;
    Ok(match f.multiplicity {
        Multiplicity::Single => one(&f.element)?,
        Multiplicity::Fixed(n) => Value::Sequence(vec![one(&f.element)?; n]),
        _ => Value::Sequence(Vec::new()),
    })
}

fn join(path: &str, name: &str) -> String {
    if path.is_empty() {
        name.to_string()
    } else {
        format!("{path}.{name}")
    }
}

fn value_error(path: &str, why: String) -> DynamicError {
    DynamicError::Value {
        path: path.to_string(),
        why,
    }
}

fn show(v: &Value) -> String {
    serde_yaml::to_string(v)
        .map(|s| s.trim().to_string())
        .unwrap_or_else(|_| format!("{v:?}"))
}
