//! `wia topic`: list, echo, pub and hz, with the ros2 CLI's argument order and output.

use anyhow::Context as _;
use clap::Subcommand;
use std::time::Duration;
use wia_runtime::shutdown::Shutdown;
use wia_runtime::topic;

/// `wia topic` subcommands.
#[derive(Subcommand)]
pub enum TopicCommand {
    /// List the topics discovered on the domain (`ROS_DOMAIN_ID`).
    List {
        /// Also show each topic's types.
        #[arg(short = 't', long)]
        show_types: bool,
        /// Seconds to listen for discovery before listing.
        #[arg(long, default_value_t = 2.0)]
        wait: f64,
        /// Print JSON: [{"name", "types"}].
        #[arg(long)]
        json: bool,
        /// Also list hidden topics (a part starting with `_`, such as an action's
        /// `/train_skill/_action/feedback` and `…/status`), as `ros2 topic list` does.
        #[arg(long)]
        include_hidden_topics: bool,
    },
    /// Print messages of a topic as YAML, like `ros2 topic echo`.
    Echo {
        /// Topic name, e.g. /joint_states.
        topic: String,
        /// Message type (found from discovery when left out), e.g. sensor_msgs/msg/JointState.
        message_type: Option<String>,
        /// Stop after this many messages.
        #[arg(long)]
        count: Option<usize>,
        /// Seconds to wait for a publisher to appear.
        #[arg(long, default_value_t = 10.0)]
        timeout: f64,
    },
    /// Publish a message given as YAML, like `ros2 topic pub`.
    Pub {
        /// Topic name, e.g. /command.
        topic: String,
        /// Message type, e.g. std_msgs/msg/String.
        message_type: String,
        /// The message in YAML, e.g. "{data: 'walk forward'}".
        #[arg(default_value = "{}")]
        values: String,
        /// Publishing rate in Hz.
        #[arg(short, long, default_value_t = 1.0)]
        rate: f64,
        /// Publish this many messages, then exit.
        #[arg(short, long)]
        times: Option<usize>,
        /// Publish one message, then exit.
        #[arg(short = '1', long)]
        once: bool,
        /// Seconds to wait for a matching subscriber before the first message.
        #[arg(short = 'w', long, default_value_t = 2.0)]
        wait_matching_subscriptions: f64,
        /// Offer transient-local durability (late subscribers get the last message).
        #[arg(long)]
        latched: bool,
    },
    /// Measure the rate of a topic, like `ros2 topic hz`.
    Hz {
        /// Topic name.
        topic: String,
        /// Message type (found from discovery when left out).
        message_type: Option<String>,
        /// Number of messages in the statistics window.
        #[arg(long, default_value_t = 10000)]
        window: usize,
        /// Stop after this many seconds and print the final statistics.
        #[arg(long)]
        duration: Option<f64>,
        /// Print the final statistics as JSON.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a `wia topic` subcommand.
pub fn run(cmd: TopicCommand) -> anyhow::Result<()> {
    let shutdown = Shutdown::install()?;
    let context = wia_runtime::node::context_from_env()?;
    match cmd {
        TopicCommand::List {
            show_types,
            wait,
            json,
            include_hidden_topics,
        } => {
            let topics = topic::list(
                &context,
                Duration::from_secs_f64(wait),
                include_hidden_topics,
            );
            print_list(&topics, show_types, json)?;
        }
        TopicCommand::Echo {
            topic: name,
            message_type,
            count,
            timeout,
        } => {
            let mut out = std::io::stdout().lock();
            topic::echo(
                &context,
                &name,
                message_type.as_deref(),
                count,
                Duration::from_secs_f64(timeout),
                &mut out,
                &shutdown,
            )
            .with_context(|| format!("wia topic echo {name}"))?;
        }
        TopicCommand::Pub {
            topic: name,
            message_type,
            values,
            rate,
            times,
            once,
            wait_matching_subscriptions,
            latched,
        } => {
            let options = topic::PublishOptions {
                rate_hz: if once { 0.0 } else { rate },
                times: if once { Some(1) } else { times },
                wait_for_subscriber: Duration::from_secs_f64(wait_matching_subscriptions),
                transient_local: latched,
            };
            topic::publish(&context, &name, &message_type, &values, &options, &shutdown)
                .with_context(|| format!("wia topic pub {name}"))?;
        }
        TopicCommand::Hz {
            topic: name,
            message_type,
            window,
            duration,
            json,
        } => {
            let options = topic::HzOptions {
                window,
                duration: duration.map(Duration::from_secs_f64),
                discovery_timeout: Duration::from_secs(10),
            };
            hz(
                &context,
                &name,
                message_type.as_deref(),
                &options,
                json,
                &shutdown,
            )?;
        }
    }
    Ok(())
}

/// `wia topic list`: names (with types when asked), or JSON.
fn print_list(topics: &[topic::TopicInfo], show_types: bool, json: bool) -> anyhow::Result<()> {
    if json {
        println!("{}", serde_json::to_string_pretty(topics)?);
        return Ok(());
    }
    for t in topics {
        if show_types {
            println!("{} [{}]", t.name, t.types.join(", "));
        } else {
            println!("{}", t.name);
        }
    }
    Ok(())
}

/// `wia topic hz`: the rate as it goes (as `ros2 topic hz` prints it), or the final
/// statistics as JSON.
fn hz(
    context: &wia_runtime::node::Context,
    name: &str,
    message_type: Option<&str>,
    options: &topic::HzOptions,
    json: bool,
    shutdown: &Shutdown,
) -> anyhow::Result<()> {
    let mut report = |s: &topic::RateStats| {
        if !json {
            println!(
                "average rate: {:.3}\n\tmin: {:.3}s max: {:.3}s std dev: {:.5}s window: {}",
                s.average_hz, s.min_period_s, s.max_period_s, s.std_dev_s, s.window
            );
        }
    };
    let stats = topic::hz(context, name, message_type, options, &mut report, shutdown)
        .with_context(|| format!("wia topic hz {name}"))?;
    if json {
        println!("{}", serde_json::to_string(&stats)?);
    }
    Ok(())
}
