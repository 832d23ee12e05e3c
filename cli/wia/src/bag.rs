//! `wia bag`: record, play, echo, info and recover MCAP bags as rosbag2 writes them.

use anyhow::Context as _;
use clap::Subcommand;
use std::path::PathBuf;
use std::time::Duration;
use wia_runtime::bag;
use wia_runtime::shutdown::Shutdown;

/// `wia bag` subcommands.
#[derive(Subcommand)]
pub enum BagCommand {
    /// Record topics into an MCAP bag (Ctrl-C finishes the file).
    Record {
        /// Output: OUT.mcap for one file, or a directory name for a rosbag2 bag directory.
        #[arg(short, long)]
        output: PathBuf,
        /// Topics to record.
        topics: Vec<String>,
        /// Record every topic discovered.
        #[arg(short, long)]
        all: bool,
        /// Stop after this many seconds.
        #[arg(long)]
        duration: Option<f64>,
        /// Stop after this many messages.
        #[arg(long)]
        max_messages: Option<u64>,
    },
    /// Publish a bag's messages with their original timing.
    Play {
        /// The bag: an .mcap file or a rosbag2 directory.
        bag: PathBuf,
        /// Playback speed factor.
        #[arg(short, long, default_value_t = 1.0)]
        rate: f64,
        /// Play again from the start at the end, until Ctrl-C.
        #[arg(short, long = "loop")]
        repeat: bool,
        /// Seconds to wait after creating publishers, so subscribers can match.
        #[arg(short, long, default_value_t = 0.5)]
        delay: f64,
    },
    /// Print a bag's messages as YAML (like `ros2 topic echo`), decoded with the bag's own
    /// message definitions, so any type prints.
    Echo {
        /// The bag: an .mcap file or a rosbag2 directory.
        bag: PathBuf,
        /// Only these topics (all when none is named).
        topics: Vec<String>,
        /// Stop after this many messages.
        #[arg(short, long)]
        count: Option<usize>,
        /// One JSON object a line: topic, type, log_time, message.
        #[arg(long)]
        json: bool,
    },
    /// Show a bag's topics, types, counts and duration.
    Info {
        /// The bag: an .mcap file or a rosbag2 directory.
        bag: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Copy every complete chunk of a damaged bag (e.g. a killed recording) into a new one.
    Recover {
        /// The damaged bag.
        input: PathBuf,
        /// The new bag.
        output: PathBuf,
    },
}

/// Runs a `wia bag` subcommand.
pub fn run(cmd: BagCommand) -> anyhow::Result<()> {
    match cmd {
        BagCommand::Record {
            output,
            topics,
            all,
            duration,
            max_messages,
        } => {
            anyhow::ensure!(all || !topics.is_empty(), "name topics to record, or --all");
            let shutdown = Shutdown::install()?;
            let context = wia_runtime::node::context_from_env()?;
            let options = bag::RecordOptions {
                topics: if all { Vec::new() } else { topics },
                duration: duration.map(Duration::from_secs_f64),
                max_messages,
            };
            let n = bag::record(&context, &output, &options, &shutdown)
                .with_context(|| format!("wia bag record -o {}", output.display()))?;
            eprintln!("recorded {n} messages to {}", output.display());
        }
        BagCommand::Play {
            bag: path,
            rate,
            repeat,
            delay,
        } => {
            // Refuse a damaged or foreign file before joining the network.
            bag::info(&path)?;
            let shutdown = Shutdown::install()?;
            let context = wia_runtime::node::context_from_env()?;
            let options = bag::PlayOptions {
                rate,
                repeat,
                delay: Duration::from_secs_f64(delay),
            };
            let n = bag::play(&context, &path, &options, &shutdown)
                .with_context(|| format!("wia bag play {}", path.display()))?;
            eprintln!("played {n} messages");
        }
        BagCommand::Echo {
            bag: path,
            topics,
            count,
            json,
        } => {
            let options = bag::EchoOptions {
                topics,
                count,
                json,
            };
            let stdout = std::io::stdout();
            let n = bag::echo(&path, &options, &mut stdout.lock())
                .with_context(|| format!("wia bag echo {}", path.display()))?;
            if n == 0 {
                eprintln!("no messages printed");
            }
        }
        BagCommand::Info { bag: path, json } => print_info(&bag::info(&path)?, json)?,
        BagCommand::Recover { input, output } => {
            let n = bag::recover(&input, &output)?;
            eprintln!("recovered {n} messages into {}", output.display());
        }
    }
    Ok(())
}

/// `wia bag info`: JSON, or the layout of `ros2 bag info`.
fn print_info(info: &bag::BagInfo, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(info)?);
        return Ok(());
    }
    println!("Files:             {}", info.path);
    println!(
        "Bag size:          {:.1} KiB",
        info.size_bytes as f64 / 1024.0
    );
    println!("Storage id:        mcap (profile {})", info.profile);
    println!("Duration:          {:.3}s", info.duration_s);
    println!("Start:             {:.9}", info.start_time_ns as f64 * 1e-9);
    println!("End:               {:.9}", info.end_time_ns as f64 * 1e-9);
    println!("Messages:          {}", info.message_count);
    println!("Chunks:            {}", info.chunk_count);
    for (i, t) in info.topics.iter().enumerate() {
        let label = if i == 0 {
            "Topic information: "
        } else {
            "                   "
        };
        println!(
            "{label}Topic: {} | Type: {} | Count: {} | Serialization Format: {}",
            t.name, t.type_name, t.message_count, t.serialization_format
        );
    }
    Ok(())
}
