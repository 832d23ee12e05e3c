//! MCAP bags exactly as rosbag2 writes them: profile `ros2`, one schema per type with
//! encoding `ros2msg` (the `.msg` text with its dependencies), channels with message
//! encoding `cdr` and `offered_qos_profiles` metadata, chunked and zstd-compressed.
//!
//! `-o OUT.mcap` writes one file; `-o OUT` writes a rosbag2 directory (`OUT/OUT_0.mcap` and
//! `metadata.yaml`) that `ros2 bag play OUT` opens. Chunks are closed at least once a second,
//! so a recorder killed with SIGKILL loses at most the last second: everything before it is
//! in complete chunks that MCAP readers (and `wia bag recover`) read back.

use crate::RuntimeError;
use crate::names;
use crate::raw::{self, SerializedMessage, Waiter};
use crate::shutdown::Shutdown;
use crate::topic::{self, ros_topic_name};
use crate::topics::Topic;
use msgs::schema::SchemaSet;
use msgs::{Message, TypeName};
use ros2_client::qos::{Durability, History};
use ros2_client::{Context, QosProfile};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufReader, BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Errors of bag recording, playback and inspection.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("{path}: {why}")]
    Io { path: String, why: String },
    #[error("{path}: not an MCAP file ({why})")]
    NotMcap { path: String, why: String },
    #[error(
        "{path}: the file is truncated or damaged ({why}); `wia bag recover {path} OUT.mcap` keeps every complete chunk"
    )]
    Truncated { path: String, why: String },
    #[error("{path}: {why}")]
    Content { path: String, why: String },
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    #[error(transparent)]
    Topic(#[from] topic::TopicError),
}

fn io_err(path: &Path) -> impl Fn(std::io::Error) -> BagError + '_ {
    move |e| BagError::Io {
        path: path.display().to_string(),
        why: e.to_string(),
    }
}

fn mcap_err(path: &Path) -> impl Fn(mcap::McapError) -> BagError + '_ {
    move |e| BagError::Io {
        path: path.display().to_string(),
        why: e.to_string(),
    }
}

/// Where a recording goes: a single `.mcap` file, or a rosbag2 directory.
fn output_paths(out: &Path) -> (PathBuf, Option<PathBuf>) {
    if out.extension().is_some_and(|e| e == "mcap") {
        (out.to_path_buf(), None)
    } else {
        let stem = out
            .file_name()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_else(|| "bag".into());
        (out.join(format!("{stem}_0.mcap")), Some(out.to_path_buf()))
    }
}

/// The QoS of a channel in rosbag2's `offered_qos_profiles` YAML.
fn qos_yaml(qos: &QosProfile) -> String {
    let reliability = match qos.reliability {
        ros2_client::qos::Reliability::BestEffort => "best_effort",
        ros2_client::qos::Reliability::Reliable { .. } => "reliable",
    };
    let durability = match qos.durability {
        Durability::TransientLocal => "transient_local",
        Durability::Volatile => "volatile",
    };
    let (history, depth) = match qos.history {
        History::KeepLast { depth } => ("keep_last", depth),
        History::KeepAll => ("keep_all", 0),
    };
    format!(
        "- history: {history}\n  depth: {depth}\n  reliability: {reliability}\n  durability: {durability}\n  \
         deadline:\n    sec: 2147483647\n    nsec: 4294967295\n  lifespan:\n    sec: 2147483647\n    nsec: 4294967295\n  \
         liveliness: automatic\n  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n  \
         avoid_ros_namespace_conventions: false\n"
    )
}

/// Whether a channel's recorded QoS was transient local (latched), from its metadata.
fn recorded_transient_local(metadata: &BTreeMap<String, String>) -> bool {
    metadata
        .get("offered_qos_profiles")
        .is_some_and(|q| q.contains("transient_local"))
}

/// Writes messages to an MCAP file as rosbag2 does.
pub struct BagWriter {
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    directory: Option<PathBuf>,
    channels: HashMap<String, (u16, String, u64)>,
    sequence: u32,
    last_flush: Instant,
    first_ns: Option<u64>,
    last_ns: u64,
}

impl BagWriter {
    /// Creates the output (`OUT.mcap`, or the rosbag2 directory `OUT/`). Refuses to
    /// overwrite an existing bag.
    pub fn create(out: &Path) -> Result<BagWriter, BagError> {
        let (path, directory) = output_paths(out);
        if out.exists() {
            return Err(BagError::Io {
                path: out.display().to_string(),
                why: "already exists; not overwriting".into(),
            });
        }
        if let Some(d) = &directory {
            std::fs::create_dir_all(d).map_err(io_err(d))?;
        }
        let file = File::create(&path).map_err(io_err(&path))?;
        let writer = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!("wia ", env!("CARGO_PKG_VERSION")))
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(1 << 20))
            .create(BufWriter::new(file))
            .map_err(mcap_err(&path))?;
        Ok(BagWriter {
            writer,
            path,
            directory,
            channels: HashMap::new(),
            sequence: 0,
            last_flush: Instant::now(),
            first_ns: None,
            last_ns: 0,
        })
    }

    /// The MCAP file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Declares a topic with a type the project knows, and the QoS it was offered with.
    pub fn add_topic(
        &mut self,
        topic: &str,
        type_name: &TypeName,
        qos: &QosProfile,
    ) -> Result<(), BagError> {
        let definition = msgs::schema::concatenated_definition(&type_name.to_string())
            .map_err(|e| self.content(topic, e))?;
        let schema = self
            .writer
            .add_schema(&type_name.to_string(), "ros2msg", definition.as_bytes())
            .map_err(mcap_err(&self.path))?;
        let mut metadata = BTreeMap::new();
        metadata.insert("offered_qos_profiles".to_string(), qos_yaml(qos));
        let id = self
            .writer
            .add_channel(schema, topic, "cdr", &metadata)
            .map_err(mcap_err(&self.path))?;
        self.channels
            .insert(topic.to_string(), (id, type_name.to_string(), 0));
        Ok(())
    }

    /// Declares a topic of the project's table ([`crate::topics`]) under its absolute name,
    /// with its type and QoS.
    pub fn add_table_topic<M: Message>(&mut self, topic: &Topic<M>) -> Result<(), BagError> {
        let name = topic.absolute();
        let ty = TypeName::parse(topic.type_name()).map_err(|e| self.content(&name, e))?;
        self.add_topic(&name, &ty, &topic.qos())
    }

    /// Writes `message` on a topic of the table (declared with [`BagWriter::add_table_topic`])
    /// as CDR; times in nanoseconds since the epoch.
    pub fn write_message<M: Message>(
        &mut self,
        topic: &Topic<M>,
        message: &M,
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), BagError> {
        let name = topic.absolute();
        let bytes = msgs::cdr::to_bytes(message).map_err(|e| self.content(&name, e))?;
        self.write(&name, &SerializedMessage(bytes), log_time, publish_time)
    }

    /// A problem with what is written on `topic`.
    fn content(&self, topic: &str, why: impl std::fmt::Display) -> BagError {
        BagError::Content {
            path: self.path.display().to_string(),
            why: format!("{topic}: {why}"),
        }
    }

    /// Writes one serialized message; times in nanoseconds since the epoch.
    pub fn write(
        &mut self,
        topic: &str,
        message: &SerializedMessage,
        log_time: u64,
        publish_time: u64,
    ) -> Result<(), BagError> {
        let path = self.path.clone();
        let (id, _, count) = self
            .channels
            .get_mut(topic)
            .ok_or_else(|| BagError::Content {
                path: path.display().to_string(),
                why: format!("topic {topic} was not added"),
            })?;
        *count += 1;
        self.sequence += 1;
        let header = mcap::records::MessageHeader {
            channel_id: *id,
            sequence: self.sequence,
            log_time,
            publish_time,
        };
        self.writer
            .write_to_known_channel(&header, &message.0)
            .map_err(mcap_err(&path))?;
        self.first_ns.get_or_insert(log_time);
        self.last_ns = self.last_ns.max(log_time);
        // Bound what a SIGKILL can lose: close the chunk at least once a second.
        if self.last_flush.elapsed() >= Duration::from_secs(1) {
            self.flush()?;
        }
        Ok(())
    }

    /// Closes the current chunk and pushes it to the file.
    pub fn flush(&mut self) -> Result<(), BagError> {
        self.last_flush = Instant::now();
        self.writer.flush().map_err(mcap_err(&self.path))
    }

    /// Writes the summary (and `metadata.yaml` for a directory); returns the message count.
    pub fn finish(mut self) -> Result<u64, BagError> {
        self.writer.finish().map_err(mcap_err(&self.path))?;
        let total: u64 = self.channels.values().map(|c| c.2).sum();
        if let Some(dir) = &self.directory {
            let start = self.first_ns.unwrap_or(0);
            let duration = self.last_ns.saturating_sub(start);
            let file = self
                .path
                .file_name()
                .map(|f| f.to_string_lossy().to_string())
                .unwrap_or_default();
            let mut topics = String::new();
            let mut channels: Vec<_> = self.channels.iter().collect();
            channels.sort_by_key(|(t, _)| t.to_string());
            for (t, (_, ty, n)) in channels {
                topics.push_str(&format!(
                    "    - topic_metadata:\n        name: {t}\n        type: {ty}\n        serialization_format: cdr\n        offered_qos_profiles: \"\"\n        type_description_hash: \"\"\n      message_count: {n}\n"
                ));
            }
            let yaml = format!(
                "rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n  duration:\n    nanoseconds: {duration}\n  starting_time:\n    nanoseconds_since_epoch: {start}\n  message_count: {total}\n  topics_with_message_count:\n{topics}  compression_format: \"\"\n  compression_mode: \"\"\n  relative_file_paths:\n    - {file}\n  files:\n    - path: {file}\n      starting_time:\n        nanoseconds_since_epoch: {start}\n      duration:\n        nanoseconds: {duration}\n      message_count: {total}\n  custom_data: ~\n  ros_distro: jazzy\n"
            );
            let meta = dir.join("metadata.yaml");
            write_atomically(&meta, yaml.as_bytes())?;
        }
        Ok(total)
    }
}

/// Writes a file so that readers see the old content or the new, never half of it.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), BagError> {
    atomic_file::write(path, bytes).map_err(io_err(path))
}

/// What `wia bag record` does.
#[derive(Debug, Clone)]
pub struct RecordOptions {
    /// Topics to record; empty records every topic discovered.
    pub topics: Vec<String>,
    /// Stop after this long (None: until shutdown).
    pub duration: Option<Duration>,
    /// Stop after this many messages in all.
    pub max_messages: Option<u64>,
}

/// Records topics until shutdown, a duration or a message count; returns the count.
pub fn record(
    context: &Context,
    out: &Path,
    options: &RecordOptions,
    shutdown: &Shutdown,
) -> Result<u64, BagError> {
    let mut rec = Recorder {
        context,
        out,
        bag: BagWriter::create(out)?,
        wanted: options.topics.iter().map(|t| names::absolute(t)).collect(),
        readers: Vec::new(),
        skipped: Vec::new(),
        waiter: Waiter::new().map_err(io_err(out))?,
    };
    let start = Instant::now();
    let mut last_discovery = Instant::now() - Duration::from_secs(1);
    let mut total = 0u64;
    let done = |total: u64| {
        shutdown.is_requested()
            || options.duration.is_some_and(|d| start.elapsed() >= d)
            || options.max_messages.is_some_and(|m| total >= m)
    };
    while !done(total) {
        // Subscribe to topics as their publishers appear.
        if last_discovery.elapsed() >= Duration::from_millis(200) {
            last_discovery = Instant::now();
            rec.subscribe_new(shutdown)?;
        }
        rec.waiter.wait(Duration::from_millis(50));
        total += rec.drain()?;
    }
    rec.bag.finish()
}

/// A recording in progress: the bag and the topics subscribed so far.
struct Recorder<'a> {
    context: &'a Context,
    out: &'a Path,
    bag: BagWriter,
    /// Absolute names of the topics to record; empty for every topic.
    wanted: Vec<String>,
    readers: Vec<(String, raw::RawReader)>,
    /// Topics that cannot be recorded, so each is warned about once.
    skipped: Vec<String>,
    waiter: Waiter,
}

impl Recorder<'_> {
    /// Whether `name` is to be recorded.
    fn wants(&self, name: &str) -> bool {
        if self.wanted.is_empty() {
            // As `ros2 bag record -a`: hidden topics (an action's) only when named.
            !name.starts_with("/rosout") && name != "/parameter_events" && !topic::is_hidden(name)
        } else {
            self.wanted.iter().any(|w| w == name)
        }
    }

    /// Subscribes to the wanted topics discovered since the last call.
    fn subscribe_new(&mut self, shutdown: &Shutdown) -> Result<(), BagError> {
        for t in self.context.discovered_topics() {
            let Some(name) = ros_topic_name(&t.name) else {
                continue;
            };
            if !self.wants(&name)
                || self.readers.iter().any(|(n, _)| *n == name)
                || self.skipped.contains(&name)
            {
                continue;
            }
            self.subscribe(name, shutdown)?;
        }
        Ok(())
    }

    /// Adds `name` to the bag and reads it; a topic that cannot be recorded is skipped with
    /// a warning, one without a publisher yet is tried again at the next discovery.
    fn subscribe(&mut self, name: String, shutdown: &Shutdown) -> Result<(), BagError> {
        let (ty, qos) = match topic::discover(self.context, &name, None, Duration::ZERO, shutdown) {
            Ok(found) => found,
            Err(topic::TopicError::NoPublisher { .. }) => return Ok(()),
            Err(e) => {
                tracing::warn!("not recording {name}: {e}");
                self.skipped.push(name);
                return Ok(());
            }
        };
        if let Err(e) = self.bag.add_topic(&name, &ty, &qos) {
            tracing::warn!("not recording {name}: {e}");
            self.skipped.push(name);
            return Ok(());
        }
        let mut reader = raw::reader(
            self.context,
            &name,
            &ty,
            &qos.clone().history(History::KeepLast { depth: 1000 }),
        )?;
        self.waiter
            .register(&mut reader, self.readers.len())
            .map_err(io_err(self.out))?;
        tracing::info!("recording {name} ({ty})");
        self.readers.push((name, reader));
        Ok(())
    }

    /// Writes every message waiting in the readers; returns how many.
    fn drain(&mut self) -> Result<u64, BagError> {
        let mut n = 0;
        for (name, reader) in &self.readers {
            reader.drain_read_notifications();
            while let Some((msg, stamp)) = raw::take(reader)? {
                let now = msgs::builtin_interfaces::Time::now().as_nanos();
                self.bag.write(name, &msg, now, stamp.unwrap_or(now))?;
                n += 1;
            }
        }
        Ok(n)
    }
}

/// One message read from a bag.
#[derive(Debug, Clone)]
pub struct BagMessage {
    pub topic: String,
    pub type_name: String,
    pub log_time: u64,
    pub publish_time: u64,
    pub data: Vec<u8>,
    /// The definition the bag stores for the type (`ros2msg`: the type's text, then its
    /// dependencies after `MSG:` lines), shared by the channel's messages.
    pub schema: Arc<str>,
    /// The channel was recorded transient local (latched).
    pub transient_local: bool,
}

/// A channel of a bag.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BagTopic {
    pub name: String,
    #[serde(rename = "type")]
    pub type_name: String,
    pub message_count: u64,
    pub serialization_format: String,
    #[serde(skip)]
    pub schema: String,
    #[serde(skip)]
    pub transient_local: bool,
}

/// What `wia bag info` shows.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BagInfo {
    pub path: String,
    pub size_bytes: u64,
    pub profile: String,
    pub message_count: u64,
    pub start_time_ns: u64,
    pub end_time_ns: u64,
    pub duration_s: f64,
    pub chunk_count: u32,
    pub topics: Vec<BagTopic>,
}

/// Finds the MCAP file of a bag given as a file or a rosbag2 directory.
pub fn resolve(path: &Path) -> Result<PathBuf, BagError> {
    if path.is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(path)
            .map_err(io_err(path))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|e| e == "mcap"))
            .collect();
        files.sort();
        return files.into_iter().next().ok_or_else(|| BagError::Content {
            path: path.display().to_string(),
            why: "directory holds no .mcap file".into(),
        });
    }
    Ok(path.to_path_buf())
}

/// Opens a bag's MCAP file at its start, refusing a file that does not begin with the MCAP
/// magic. Nothing more is read: bags are streamed.
fn open_mcap(path: &Path) -> Result<(PathBuf, File), BagError> {
    let file = resolve(path)?;
    let mut f = File::open(&file).map_err(io_err(&file))?;
    let start = read_at_most(&mut f, mcap::MAGIC.len()).map_err(io_err(&file))?;
    if start != mcap::MAGIC {
        return Err(BagError::NotMcap {
            path: file.display().to_string(),
            why: "no MCAP magic at the start".into(),
        });
    }
    f.seek(SeekFrom::Start(0)).map_err(io_err(&file))?;
    Ok((file, f))
}

/// Up to `n` bytes from the reader's position (fewer at the end of the file).
fn read_at_most(f: &mut impl Read, n: usize) -> std::io::Result<Vec<u8>> {
    let mut buf = Vec::with_capacity(n);
    f.take(n as u64).read_to_end(&mut buf)?;
    Ok(buf)
}

/// Reads the summary of a complete bag: the header, the footer and the summary section
/// (seeking to them; the messages are not read).
pub fn info(path: &Path) -> Result<BagInfo, BagError> {
    let (file, mut f) = open_mcap(path)?;
    let shown = file.display().to_string();
    let size = f.metadata().map_err(io_err(&file))?.len();
    let truncated = |why: String| BagError::Truncated {
        path: shown.clone(),
        why,
    };
    f.seek(SeekFrom::End(
        -(mcap::MAGIC.len().min(size as usize) as i64),
    ))
    .map_err(io_err(&file))?;
    if read_at_most(&mut f, mcap::MAGIC.len()).map_err(io_err(&file))? != mcap::MAGIC
        || size < 2 * mcap::MAGIC.len() as u64
    {
        return Err(truncated("no MCAP magic at the end".into()));
    }
    let summary = read_summary(&mut f)
        .map_err(|e| truncated(e.to_string()))?
        .ok_or_else(|| truncated("no summary section".into()))?;
    f.seek(SeekFrom::Start(0)).map_err(io_err(&file))?;
    let header_profile = read_profile(&mut f).unwrap_or_default();
    let stats = summary.stats.clone().ok_or_else(|| BagError::Content {
        path: shown.clone(),
        why: "no statistics record".into(),
    })?;
    let mut topics: Vec<BagTopic> = summary
        .channels
        .values()
        .map(|c| BagTopic {
            name: c.topic.clone(),
            type_name: c
                .schema
                .as_ref()
                .map(|s| s.name.clone())
                .unwrap_or_default(),
            message_count: stats
                .channel_message_counts
                .get(&c.id)
                .copied()
                .unwrap_or(0),
            serialization_format: c.message_encoding.clone(),
            schema: c
                .schema
                .as_ref()
                .map(|s| String::from_utf8_lossy(&s.data).to_string())
                .unwrap_or_default(),
            transient_local: recorded_transient_local(&c.metadata),
        })
        .collect();
    topics.sort_by(|a, b| a.name.cmp(&b.name));
    let (start, end) = if stats.message_count == 0 {
        (0, 0)
    } else {
        (stats.message_start_time, stats.message_end_time)
    };
    Ok(BagInfo {
        path: shown,
        size_bytes: size,
        profile: header_profile,
        message_count: stats.message_count,
        start_time_ns: start,
        end_time_ns: end,
        duration_s: end.saturating_sub(start) as f64 * 1e-9,
        chunk_count: stats.chunk_count,
        topics,
    })
}

/// The summary section, read with mcap's seeking summary reader.
fn read_summary(f: &mut File) -> mcap::McapResult<Option<mcap::Summary>> {
    use mcap::sans_io::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
    let mut options = SummaryReaderOptions::default().with_record_length_limit(MAX_RECORD_BYTES);
    if let Ok(m) = f.metadata() {
        options = options.with_file_size(m.len());
    }
    let mut reader = SummaryReader::new_with_options(options);
    while let Some(event) = reader.next_event() {
        match event? {
            SummaryReadEvent::ReadRequest(need) => {
                let n = f.read(reader.insert(need))?;
                reader.notify_read(n);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let pos = f.seek(to)?;
                reader.notify_seeked(pos);
            }
        }
    }
    Ok(reader.finish())
}

/// The profile of the header record, the first after the magic.
fn read_profile(f: &mut File) -> Option<String> {
    // magic, opcode (1 byte), record length (8 bytes, little endian), record.
    let start = read_at_most(f, mcap::MAGIC.len() + 9).ok()?;
    let (&opcode, len) = start.get(mcap::MAGIC.len()..)?.split_first()?;
    let len = u64::from_le_bytes(len.try_into().ok()?);
    // A header is two short strings; anything longer is not one.
    let body = read_at_most(f, len.min(1 << 20) as usize).ok()?;
    match mcap::parse_record(opcode, &body).ok()? {
        mcap::records::Record::Header(h) => Some(h.profile),
        _ => None,
    }
}

/// The messages of a bag in file order, read from the file as they are asked for (memory:
/// about one chunk). With `recover`, a damaged file ends at its damage (with a warning)
/// instead of with an error.
pub struct BagMessages {
    path: String,
    reader: mcap::io::MessageReader<BufReader<File>>,
    recover: bool,
    read: u64,
    done: bool,
    /// Each channel's schema text, made once.
    schemas: HashMap<u16, Arc<str>>,
}

/// The largest MCAP record (a chunk compressed or not, or any other record) a bag may hold:
/// a corrupt length field asks the reader to allocate that much before any check, so every
/// read is capped (rosbag2 and this project write chunks of a few MB).
pub const MAX_RECORD_BYTES: usize = 256 << 20;

/// Streams a bag's messages (see [`BagMessages`]).
pub fn messages(path: &Path, recover: bool) -> Result<BagMessages, BagError> {
    let (file, f) = open_mcap(path)?;
    let options =
        mcap::sans_io::LinearReaderOptions::default().with_record_length_limit(MAX_RECORD_BYTES);
    Ok(BagMessages {
        path: file.display().to_string(),
        reader: mcap::io::MessageReader::new_with_options(BufReader::new(f), options),
        recover,
        read: 0,
        done: false,
        schemas: HashMap::new(),
    })
}

impl Iterator for BagMessages {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let item = match self.reader.next()? {
            Ok(m) => self.convert(m),
            Err(e) if self.recover => {
                tracing::warn!(
                    "{}: stopped at damage ({e}); kept {} messages",
                    self.path,
                    self.read
                );
                self.done = true;
                return None;
            }
            Err(e) => Err(BagError::Truncated {
                path: self.path.clone(),
                why: e.to_string(),
            }),
        };
        match &item {
            Ok(_) => self.read += 1,
            Err(_) => self.done = true,
        }
        Some(item)
    }
}

impl BagMessages {
    fn convert(&mut self, m: mcap::Message<'static>) -> Result<BagMessage, BagError> {
        if m.channel.message_encoding != "cdr" {
            return Err(BagError::Content {
                path: self.path.clone(),
                why: format!(
                    "topic {} has message encoding '{}', not cdr",
                    m.channel.topic, m.channel.message_encoding
                ),
            });
        }
        let schema = m.channel.schema.as_ref();
        let text = self
            .schemas
            .entry(m.channel.id)
            .or_insert_with(|| {
                schema
                    .map(|s| String::from_utf8_lossy(&s.data).into())
                    .unwrap_or_else(|| "".into())
            })
            .clone();
        Ok(BagMessage {
            topic: m.channel.topic.clone(),
            type_name: schema.map(|s| s.name.clone()).unwrap_or_default(),
            log_time: m.log_time,
            publish_time: m.publish_time,
            data: m.data.into_owned(),
            schema: text,
            transient_local: recorded_transient_local(&m.channel.metadata),
        })
    }
}

/// Reads every message of a bag in file order into memory, with its topics (for tools that
/// need them all; the others stream with [`messages`]). With `recover`, a truncated file
/// yields the messages of its complete chunks instead of an error.
pub fn read_messages(
    path: &Path,
    recover: bool,
) -> Result<(Vec<BagMessage>, Vec<BagTopic>), BagError> {
    let mut all = Vec::new();
    let mut topics: BTreeMap<String, BagTopic> = BTreeMap::new();
    for m in messages(path, recover)? {
        let m = m?;
        topics
            .entry(m.topic.clone())
            .or_insert_with(|| topic_of(&m))
            .message_count += 1;
        all.push(m);
    }
    Ok((all, topics.into_values().collect()))
}

/// The channel a message came on (its count still zero).
fn topic_of(m: &BagMessage) -> BagTopic {
    BagTopic {
        name: m.topic.clone(),
        type_name: m.type_name.clone(),
        message_count: 0,
        serialization_format: "cdr".into(),
        schema: m.schema.to_string(),
        transient_local: m.transient_local,
    }
}

/// Rewrites what is readable of a damaged bag into a complete one, streaming; returns the
/// count.
pub fn recover(input: &Path, output: &Path) -> Result<u64, BagError> {
    let mut bag = BagWriter::create(output)?;
    for m in messages(input, true)? {
        let m = m?;
        if !bag.channels.contains_key(&m.topic) {
            let ty = TypeName::parse(&m.type_name).map_err(|e| BagError::Content {
                path: input.display().to_string(),
                why: e.to_string(),
            })?;
            let qos = if m.transient_local {
                crate::qos::latched()
            } else {
                crate::qos::reliable()
            };
            add_topic_with_schema(&mut bag, &m.topic, &ty, &m.schema, &qos)?;
        }
        bag.write(
            &m.topic,
            &SerializedMessage(m.data),
            m.log_time,
            m.publish_time,
        )?;
    }
    bag.finish()
}

fn add_topic_with_schema(
    bag: &mut BagWriter,
    topic: &str,
    ty: &TypeName,
    schema: &str,
    qos: &QosProfile,
) -> Result<(), BagError> {
    let id = bag
        .writer
        .add_schema(&ty.to_string(), "ros2msg", schema.as_bytes())
        .map_err(mcap_err(&bag.path))?;
    let mut metadata = BTreeMap::new();
    metadata.insert("offered_qos_profiles".to_string(), qos_yaml(qos));
    let channel = bag
        .writer
        .add_channel(id, topic, "cdr", &metadata)
        .map_err(mcap_err(&bag.path))?;
    bag.channels
        .insert(topic.to_string(), (channel, ty.to_string(), 0));
    Ok(())
}

/// Plays the bag once from the start with its original timing (scaled by `rate`); returns
/// how many messages were sent and whether a shutdown stopped it.
fn play_once(
    path: &Path,
    writers: &HashMap<String, raw::RawWriter>,
    rate: f64,
    shutdown: &Shutdown,
) -> Result<(u64, bool), BagError> {
    let wall_start = Instant::now();
    let (mut first, mut sent) = (None, 0);
    for m in messages(path, false)? {
        let m = m?;
        let first = *first.get_or_insert(m.log_time);
        let offset =
            Duration::from_nanos(((m.log_time.saturating_sub(first)) as f64 / rate) as u64);
        if let Some(wait) = offset.checked_sub(wall_start.elapsed())
            && !shutdown.sleep(wait)
        {
            return Ok((sent, true));
        }
        if shutdown.is_requested() {
            return Ok((sent, true));
        }
        let w = writers.get(&m.topic).ok_or_else(|| BagError::Content {
            path: path.display().to_string(),
            why: format!(
                "{}: a message on a channel the summary does not list",
                m.topic
            ),
        })?;
        w.write(
            SerializedMessage(m.data),
            Some(raw::from_nanos(m.publish_time)),
        )
        .map_err(|e| RuntimeError::Dds(format!("{}: write failed: {e:?}", m.topic)))?;
        sent += 1;
    }
    Ok((sent, false))
}

/// How `wia bag echo` prints.
#[derive(Debug, Clone, Default)]
pub struct EchoOptions {
    /// Only these topics (absolute or relative names); all when empty.
    pub topics: Vec<String>,
    /// Stop after this many messages.
    pub count: Option<usize>,
    /// One JSON object a line (`topic`, `type`, `log_time`, `message`) instead of YAML.
    pub json: bool,
}

/// Prints a bag's messages, decoded with the definitions the bag itself stores (so types
/// wia has never seen print too), streaming; returns how many were printed. YAML as `ros2
/// topic echo` prints it, each message after a `# TOPIC LOG_TIME` comment and followed by
/// `---`.
pub fn echo(path: &Path, options: &EchoOptions, out: &mut dyn Write) -> Result<usize, BagError> {
    let wanted: Vec<String> = options.topics.iter().map(|t| names::absolute(t)).collect();
    let mut schemas: HashMap<String, (TypeName, SchemaSet)> = HashMap::new();
    let mut printed = 0;
    let content = |why: String| BagError::Content {
        path: path.display().to_string(),
        why,
    };
    for m in messages(path, false)? {
        if options.count.is_some_and(|c| printed >= c) {
            break;
        }
        let m = m?;
        if !wanted.is_empty() && !wanted.contains(&names::absolute(&m.topic)) {
            continue;
        }
        if !schemas.contains_key(&m.topic) {
            let parsed = bag_schema(&m).map_err(|e| content(format!("{}: {e}", m.topic)))?;
            schemas.insert(m.topic.clone(), parsed);
        }
        let (ty, set) = &schemas[&m.topic];
        let value = msgs::dynamic::decode(set, ty, &m.data)
            .map_err(|e| content(format!("{}: cannot decode a message: {e}", m.topic)))?;
        print_message(out, &m, &value, options.json).map_err(|e| content(e.to_string()))?;
        printed += 1;
    }
    Ok(printed)
}

/// The type and definitions of a message's channel: the bag's own `ros2msg` schema, or
/// wia's definition when the bag stores none.
fn bag_schema(m: &BagMessage) -> Result<(TypeName, SchemaSet), msgs::schema::SchemaError> {
    let ty = TypeName::parse(&m.type_name)?;
    let set = if m.schema.trim().is_empty() {
        SchemaSet::builtin(&ty.to_string())?
    } else {
        SchemaSet::from_concatenated(&ty.to_string(), &m.schema)?
    };
    Ok((ty, set))
}

fn print_message(
    out: &mut dyn Write,
    m: &BagMessage,
    value: &serde_yaml::Value,
    json: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    if json {
        let line = serde_json::json!({
            "topic": m.topic,
            "type": m.type_name,
            "log_time": m.log_time,
            "message": value,
        });
        writeln!(out, "{line}")?;
    } else {
        let text = serde_yaml::to_string(value)?;
        writeln!(out, "# {} {}\n{text}---", m.topic, m.log_time)?;
    }
    Ok(())
}

/// What `wia bag play` does.
#[derive(Debug, Clone)]
pub struct PlayOptions {
    /// Playback speed factor (2.0 plays twice as fast).
    pub rate: f64,
    /// Start again at the end, until shutdown.
    pub repeat: bool,
    /// Wait this long after creating the publishers, so subscribers can match.
    pub delay: Duration,
}

/// Publishes a bag's messages with their original timing; returns how many were sent.
pub fn play(
    context: &Context,
    path: &Path,
    options: &PlayOptions,
    shutdown: &Shutdown,
) -> Result<u64, BagError> {
    if !(options.rate > 0.0 && options.rate.is_finite()) {
        return Err(BagError::Content {
            path: path.display().to_string(),
            why: format!("--rate must be positive, got {}", options.rate),
        });
    }
    // The channels come from the summary, so every publisher exists (and can match its
    // subscribers) before the first message; the messages are streamed from the file.
    let topics = info(path)?.topics;
    let mut writers = HashMap::new();
    for t in &topics {
        let ty = TypeName::parse(&t.type_name).map_err(|e| BagError::Content {
            path: path.display().to_string(),
            why: format!("{}: {e}", t.name),
        })?;
        let qos = if t.transient_local {
            crate::qos::latched()
        } else {
            crate::qos::reliable()
        };
        writers.insert(t.name.clone(), raw::writer(context, &t.name, &ty, &qos)?);
    }
    shutdown.sleep(options.delay);
    let mut sent = 0;
    loop {
        let (played, stopped) = play_once(path, &writers, options.rate, shutdown)?;
        sent += played;
        if stopped || played == 0 || !options.repeat || shutdown.is_requested() {
            break;
        }
    }
    for (topic, w) in &writers {
        if !raw::wait_for_delivery(w) {
            tracing::warn!("{topic}: not every subscriber acknowledged the last messages");
        }
    }
    Ok(sent)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_bag(dir: &Path, name: &str, n: u64) -> PathBuf {
        let out = dir.join(name);
        let mut bag = BagWriter::create(&out).unwrap();
        bag.add_table_topic(&crate::topics::COMMAND).unwrap();
        for i in 0..n {
            let m = msgs::std_msgs::String {
                data: format!("walk forward {i}"),
            };
            let t = 1_000_000_000 + i * 10_000_000;
            bag.write_message(&crate::topics::COMMAND, &m, t, t)
                .unwrap();
        }
        assert_eq!(bag.finish().unwrap(), n);
        out
    }

    #[test]
    fn writes_and_reads_back_a_bag_file_and_a_rosbag2_directory() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["one.mcap", "dir_bag"] {
            let out = sample_bag(dir.path(), name, 50);
            let info = info(&out).unwrap();
            assert_eq!(info.profile, "ros2");
            assert_eq!(info.message_count, 50);
            assert_eq!(info.topics[0].name, "/command", "the table's name, rooted");
            assert_eq!(info.topics[0].type_name, "std_msgs/msg/String");
            assert!((info.duration_s - 0.49).abs() < 1e-6, "{}", info.duration_s);
            let (messages, _) = read_messages(&out, false).unwrap();
            let last: msgs::std_msgs::String = msgs::cdr::from_bytes(&messages[49].data).unwrap();
            assert_eq!(last.data, "walk forward 49");
        }
        assert!(dir.path().join("dir_bag/metadata.yaml").exists());
        assert!(dir.path().join("dir_bag/dir_bag_0.mcap").exists());
        // Never overwrite a recording.
        assert!(BagWriter::create(&dir.path().join("one.mcap")).is_err());
    }

    #[test]
    fn truncated_and_foreign_files_are_clear_errors_and_recover_keeps_complete_chunks() {
        let dir = tempfile::tempdir().unwrap();
        let out = sample_bag(dir.path(), "full.mcap", 2000);
        let bytes = std::fs::read(&out).unwrap();
        let cut = dir.path().join("cut.mcap");
        std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
        assert!(
            matches!(info(&cut), Err(BagError::Truncated { .. })),
            "{:?}",
            info(&cut)
        );
        assert!(matches!(
            read_messages(&cut, false),
            Err(BagError::Truncated { .. })
        ));
        let foreign = dir.path().join("foreign.mcap");
        std::fs::write(&foreign, b"this is not a bag at all").unwrap();
        let e = info(&foreign).unwrap_err();
        assert!(matches!(e, BagError::NotMcap { .. }), "{e}");
        for len in [0, 3, 8, 20, 100] {
            std::fs::write(&cut, &bytes[..len.min(bytes.len())]).unwrap();
            assert!(info(&cut).is_err());
            let _ = read_messages(&cut, true); // must not panic
        }
        std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
        let fixed = dir.path().join("fixed.mcap");
        let kept = recover(&cut, &fixed).unwrap();
        assert!(kept > 0 && kept <= 2000, "{kept}");
        assert_eq!(info(&fixed).unwrap().message_count, kept);
    }
}
