//! The ROS 2 command-line conventions, parsed as rcl does:
//! `PROGRAM [own args] --ros-args [-p name:=value] [--params-file FILE] [-r from:=to]
//! [-r __ns:=/ns] [-r __node:=name] [--log-level LEVEL] [--] [own args]`.

use std::path::PathBuf;

/// A malformed ROS argument.
#[derive(Debug, thiserror::Error)]
pub enum RosArgsError {
    #[error("--ros-args: '{flag}' needs a value")]
    MissingValue { flag: String },
    #[error("--ros-args: '{0}' is not of the form name:=value")]
    NotAssignment(String),
    #[error(
        "--ros-args: unknown argument '{0}' (supported: -p/--param, --params-file, -r/--remap, --log-level)"
    )]
    Unknown(String),
    #[error("--ros-args: parameter '{name}' has a value that is not YAML: {why}")]
    BadValue { name: String, why: String },
    #[error("--ros-args: {0}")]
    LogLevel(#[from] crate::logging::BadLevel),
}

/// The ROS part of a command line.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// `-p name:=value`, in order; values parsed as YAML (`1`, `0.5`, `true`, `'text'`, `[1, 2]`).
    pub params: Vec<(String, serde_yaml::Value)>,
    /// `--params-file FILE`, in order; later files override earlier ones.
    pub params_files: Vec<PathBuf>,
    /// `-r __ns:=/ns`.
    pub namespace: Option<String>,
    /// `-r __node:=name`.
    pub node_name: Option<String>,
    /// Topic remappings `-r from:=to`.
    pub remaps: Vec<(String, String)>,
    /// `--log-level LEVEL` and `--log-level NAME:=LEVEL`, in order (later ones win).
    pub log_levels: Vec<crate::logging::LogLevel>,
}

impl RosArgs {
    /// Splits a full command line (program name first) into the program's own arguments
    /// (program name kept first, for clap) and the ROS arguments.
    pub fn split(
        args: impl IntoIterator<Item = String>,
    ) -> Result<(Vec<String>, RosArgs), RosArgsError> {
        let mut own = Vec::new();
        let mut ros = RosArgs::default();
        let mut it = args.into_iter();
        while let Some(arg) = it.next() {
            if arg != "--ros-args" {
                own.push(arg);
                continue;
            }
            // Inside a --ros-args section until `--` or the end.
            while let Some(a) = it.next() {
                let mut value = |flag: &str| {
                    it.next()
                        .ok_or(RosArgsError::MissingValue { flag: flag.into() })
                };
                match a.as_str() {
                    "--" => break,
                    "--ros-args" => {}
                    "-p" | "--param" => {
                        let (name, v) = assignment(&value(&a)?)?;
                        let parsed =
                            serde_yaml::from_str(&v).map_err(|e| RosArgsError::BadValue {
                                name: name.clone(),
                                why: e.to_string(),
                            })?;
                        ros.params.push((name, parsed));
                    }
                    "--params-file" => ros.params_files.push(PathBuf::from(value(&a)?)),
                    "-r" | "--remap" => {
                        let (from, to) = assignment(&value(&a)?)?;
                        match from.as_str() {
                            "__ns" => ros.namespace = Some(to),
                            "__node" | "__name" => ros.node_name = Some(to),
                            _ => ros.remaps.push((from, to)),
                        }
                    }
                    "--log-level" => ros.log_levels.push(value(&a)?.parse()?),
                    other => return Err(RosArgsError::Unknown(other.to_string())),
                }
            }
        }
        Ok((own, ros))
    }

    /// The node's name (`-r __node:=…` or `default_name`) and namespace (`-r __ns:=…`,
    /// default `/`, always absolute).
    pub fn name_and_namespace(&self, default_name: &str) -> (String, String) {
        let name = self
            .node_name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let mut namespace = self.namespace.clone().unwrap_or_else(|| "/".to_string());
        if !namespace.starts_with('/') {
            namespace.insert(0, '/');
        }
        (name, namespace)
    }

    /// The node's fully qualified name, e.g. `/robot1/digit_sim`.
    pub fn fully_qualified_name(&self, default_name: &str) -> String {
        let (name, namespace) = self.name_and_namespace(default_name);
        fully_qualified(&namespace, &name)
    }

    /// Applies the topic remappings to a topic name (exact match, as rcl does).
    pub fn remap<'a>(&'a self, topic: &'a str) -> &'a str {
        self.remaps
            .iter()
            .rev()
            .find(|(from, _)| from == topic)
            .map(|(_, to)| to.as_str())
            .unwrap_or(topic)
    }
}

/// `/ns` + `name` → `/ns/name` (`/name` in the root namespace).
pub(crate) fn fully_qualified(namespace: &str, name: &str) -> String {
    if namespace == "/" {
        format!("/{name}")
    } else {
        format!("{namespace}/{name}")
    }
}

fn assignment(s: &str) -> Result<(String, String), RosArgsError> {
    let (a, b) = s
        .split_once(":=")
        .ok_or_else(|| RosArgsError::NotAssignment(s.to_string()))?;
    if a.is_empty() {
        return Err(RosArgsError::NotAssignment(s.to_string()));
    }
    Ok((a.to_string(), b.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn split(s: &str) -> Result<(Vec<String>, RosArgs), RosArgsError> {
        RosArgs::split(s.split_whitespace().map(String::from))
    }

    #[test]
    fn parses_the_ros_conventions() {
        let (own, ros) = split(
            "digit_sim --verbose --ros-args -p rate_hz:=500 -p name:='left' --params-file p.yaml \
             -r __ns:=/robot1 -r __node:=sim2 -r joint_states:=js --log-level debug -- --extra",
        )
        .unwrap();
        assert_eq!(own, vec!["digit_sim", "--verbose", "--extra"]);
        assert_eq!(
            ros.params[0],
            ("rate_hz".into(), serde_yaml::Value::from(500))
        );
        assert_eq!(ros.params[1].1, serde_yaml::Value::from("left"));
        assert_eq!(ros.params_files, vec![PathBuf::from("p.yaml")]);
        assert_eq!(ros.namespace.as_deref(), Some("/robot1"));
        assert_eq!(ros.node_name.as_deref(), Some("sim2"));
        assert_eq!(ros.remap("joint_states"), "js");
        assert_eq!(ros.remap("odom"), "odom");
        assert_eq!(
            ros.log_levels,
            vec![crate::logging::LogLevel {
                logger: None,
                level: crate::logging::Level::Debug
            }]
        );
    }

    #[test]
    fn rejects_malformed_arguments_with_a_reason() {
        assert!(matches!(
            split("x --ros-args -p rate"),
            Err(RosArgsError::NotAssignment(_))
        ));
        assert!(matches!(
            split("x --ros-args -p"),
            Err(RosArgsError::MissingValue { .. })
        ));
        assert!(matches!(
            split("x --ros-args --bogus"),
            Err(RosArgsError::Unknown(_))
        ));
        assert!(matches!(
            split("x --ros-args -p a:=[1,"),
            Err(RosArgsError::BadValue { .. })
        ));
        let e = split("x --ros-args --log-level loud").unwrap_err();
        assert!(e.to_string().contains("'loud' is not a log level"), "{e}");
    }
}
