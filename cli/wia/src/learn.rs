//! `wia learn "COMMAND" [--budget-steps N] [--out DIR] [--json]`: the main job. One command
//! goes through the whole pipeline — refine (the embedded refiner and the skill library) →
//! text-to-motion → retarget → train (warm-started from the closest skill) → evaluate →
//! run on the simulated Digit → add to the skill library — and leaves in DIR the
//! checkpoint, reward_curve.png, motion_frames.png (human and robot, as the paper's
//! figure), skill.gif (the new skill on the simulated Digit, its reference ghosted),
//! session.mcap (every topic the nodes would publish), rollout.mcap (the same run as a bag)
//! and summary.json. With `--motion FILE` (BVH, HumanML3D `new_joints` or the project's
//! .npy) the user's motion replaces text-to-motion.

use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use human_motion::Motion;
use indicatif::{ProgressBar, ProgressStyle};
use msgs::Message;
use msgs::builtin_interfaces::Time;
use msgs::wia_msgs::{RefineResult, SkillReady, TrainProgress};
use policy_runner::local::RunReport;
use refine_chat::{EmbeddedRefiner, session};
use robot_model::RobotModel;
use robot_model::reference::Provenance;
use serde_json::json;
use trainer::eval::EvalResult;
use trainer::reference::PreparedReference;
use trainer::{TrainConfig, Trainer};
use wia_runtime::bag::BagWriter;
use wia_runtime::topics::{self, Topic};

/// `wia learn` arguments.
#[derive(Args)]
pub struct LearnArgs {
    /// What the robot should do, or how to change what it does ("walk forward", "wave to
    /// a friend", then "slow down").
    pub command: String,
    /// Environment-step budget of the training stage.
    #[arg(long, default_value_t = 40_000)]
    pub budget_steps: u64,
    /// Output directory (default: learn/<skill name>).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Where the human motion comes from: `t2m` (the text-to-motion model), `procedural`
    /// (the corpus generator rendering the refined prompt's actions), `auto` (t2m, and
    /// procedural when 8 generated samples all fail the prompt's semantic check), or a
    /// motion file of your own — .bvh, HumanML3D `new_joints` .npy or the project's .npy —
    /// which skips text-to-motion (the command then names the skill as given).
    #[arg(long, default_value = "auto")]
    pub motion: String,
    /// Conversation state (default: $WIA_CONVERSATION or ~/.local/share/wia/conversation.json).
    #[arg(long)]
    pub conversation: Option<PathBuf>,
    /// Train from scratch even when the library has a close skill.
    #[arg(long)]
    pub no_warm_start: bool,
    /// Do not add the trained skill to the local skill library.
    #[arg(long)]
    pub no_library: bool,
    /// Add the skill to the library even when its evaluation misses the bar (it fell, in
    /// evaluation or on the simulated Digit).
    #[arg(long)]
    pub keep_unlearned: bool,
    /// Parallel environments.
    #[arg(long, default_value_t = TrainConfig::default().envs)]
    pub envs: usize,
    /// Simulation threads.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Seed (sampling, training).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Print the summary as JSON (one object) instead of a progress display.
    #[arg(long)]
    pub json: bool,
}

/// The request id of the one request `wia learn` records in its session bag.
const LEARN_REQUEST_ID: &str = "learn-0";

/// Records what the pipeline's nodes would publish, on their topics.
struct Session {
    bag: BagWriter,
}

impl Session {
    fn new(path: &Path) -> anyhow::Result<Self> {
        let mut bag = BagWriter::create(path)?;
        bag.add_table_topic(&topics::COMMAND)?;
        bag.add_table_topic(&topics::MOTION_PROMPT)?;
        bag.add_table_topic(&topics::REFINE_STATUS)?;
        bag.add_table_topic(&topics::HUMAN_MOTION)?;
        bag.add_table_topic(&topics::REFERENCE_TRAJECTORY)?;
        bag.add_table_topic(&topics::TRAIN_PROGRESS)?;
        bag.add_table_topic(&topics::SKILL_READY)?;
        Ok(Self { bag })
    }

    fn write<M: Message>(&mut self, topic: &Topic<M>, m: &M) -> anyhow::Result<()> {
        let t = Time::now().as_nanos();
        self.bag.write_message(topic, m, t, t)?;
        Ok(())
    }
}

fn header() -> msgs::std_msgs::Header {
    msgs::std_msgs::Header {
        stamp: Time::now(),
        frame_id: String::new(),
    }
}

/// Copies a checkpoint directory into the library atomically (a temporary sibling, then a
/// rename), replacing an older skill of the same name.
fn copy_into_library(checkpoint: &Path, library: &Path, name: &str) -> anyhow::Result<PathBuf> {
    std::fs::create_dir_all(library)?;
    let dest = library.join(name);
    let tmp = library.join(format!(".{name}.part"));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp)?;
    for e in std::fs::read_dir(checkpoint)? {
        let e = e?;
        if e.file_type()?.is_file() {
            std::fs::copy(e.path(), tmp.join(e.file_name()))?;
        }
    }
    // Rename-aside: a kill never leaves the library without the skill.
    trainer::checkpoint::replace_dir(&tmp, &dest)?;
    Ok(dest)
}

impl LearnArgs {
    /// The defaults of the command line for `command` (what `wia refine` trains with).
    pub fn for_command(command: &str, json: bool) -> Self {
        Self {
            command: command.to_string(),
            budget_steps: 40_000,
            out: None,
            motion: "auto".into(),
            conversation: None,
            no_warm_start: false,
            no_library: false,
            keep_unlearned: false,
            envs: TrainConfig::default().envs,
            threads: 2,
            seed: 1,
            json,
        }
    }
}

/// Runs `wia learn` with the embedded refiner.
pub fn run(a: LearnArgs) -> anyhow::Result<()> {
    let mut refiner = EmbeddedRefiner::load_default()?;
    run_with(a, &mut refiner)
}

/// Runs `wia learn` with `refiner` for the first stage.
pub fn run_with(a: LearnArgs, refiner: &mut dyn refine_chat::Refiner) -> anyhow::Result<()> {
    let p = Pipeline::start(&a)?;
    let (job, mut bag) = refine_prompt(&p, refiner)?;
    let human = generate_motion(&p, &job, &mut bag)?;
    let reference = retarget_onto_digit(&p, &job, &human, &mut bag)?;
    let trained = train_skill(&p, &job, &reference, &mut bag)?;
    let eval = evaluate_skill(&p, &reference, &trained)?;
    let rollout = run_on_digit(&p, &job, &reference, &trained)?;
    let library = add_to_library(&p, &job, &trained, &eval, &rollout, bag)?;
    Learned {
        job,
        human,
        reference,
        trained,
        eval,
        rollout,
        library,
    }
    .finish(&p)
}

/// What every stage reads: the request and the progress display.
struct Pipeline<'a> {
    a: &'a LearnArgs,
    /// `--motion FILE`: the user's motion, which replaces text-to-motion.
    motion_file: Option<PathBuf>,
    pb: ProgressBar,
    wall: Instant,
}

impl<'a> Pipeline<'a> {
    /// Checks the arguments, prints the plan and sets up the progress display.
    fn start(a: &'a LearnArgs) -> anyhow::Result<Self> {
        let wall = Instant::now();
        anyhow::ensure!(a.budget_steps > 0, "--budget-steps must be positive");
        let source = a.motion.as_str();
        let motion_file =
            (!matches!(source, "auto" | "t2m" | "procedural")).then(|| PathBuf::from(source));
        if let Some(f) = motion_file.as_ref().filter(|f| !f.is_file()) {
            bail!(
                "--motion must be auto, t2m, procedural or a motion file (.bvh, .npy); {} is not a file",
                f.display()
            );
        }
        let per_iteration = (a.envs * TrainConfig::default().rollout) as u64;
        let plan = format!(
            "wia learn \"{}\": training budget {} environment steps ({} PPO iterations of {} envs × {} steps; \
             the progress line shows the rate)",
            a.command,
            a.budget_steps,
            a.budget_steps.div_ceil(per_iteration),
            a.envs,
            TrainConfig::default().rollout,
        );
        // With --json, stdout carries the summary object only.
        if a.json {
            eprintln!("{plan}");
        } else {
            println!("{plan}");
        }
        let pb = if a.json {
            ProgressBar::hidden()
        } else {
            ProgressBar::new(600)
        };
        pb.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        Ok(Self {
            a,
            motion_file,
            pb,
            wall,
        })
    }

    /// Shows that stage `n` (of 0..6) began.
    fn stage(&self, n: u64, what: &str) {
        self.pb.set_position(n * 100);
        self.pb.set_message(what.to_string());
        if self.a.json {
            tracing::info!("stage {n}/6: {what}");
        }
    }
}

/// What the refine stage decides, read by every later stage.
struct Job {
    outcome: session::Outcome,
    /// The checkpoint to warm-start from.
    init: Option<PathBuf>,
    /// The skill's name (the prompt's slug).
    name: String,
    out: PathBuf,
    conversation: PathBuf,
    roots: Vec<(PathBuf, &'static str)>,
}

impl Job {
    fn prompt(&self) -> &str {
        &self.outcome.refinement.prompt
    }
}

/// Stage 1, refine: the new prompt and the closest trained skill; creates the output
/// directory and the session bag.
fn refine_prompt(
    p: &Pipeline,
    refiner: &mut dyn refine_chat::Refiner,
) -> anyhow::Result<(Job, Session)> {
    p.stage(0, "refining the prompt");
    let a = p.a;
    let roots = skill_catalogue::default_roots();
    let conversation = a
        .conversation
        .clone()
        .unwrap_or_else(refine_chat::conversation::default_path);
    let outcome = match &p.motion_file {
        // The turn is recorded once the skill is learned (add_to_library): a run that fails
        // or is killed leaves the conversation as it was, so running it again applies it once.
        None => session::turn(refiner, &a.command, &conversation, &roots, false)?,
        Some(_) => user_motion_outcome(refiner, &a.command, &conversation, &roots)?,
    };
    let init = if a.no_warm_start {
        None
    } else {
        outcome.closest.as_ref().map(|e| e.checkpoint.clone())
    };
    let name = robot_model::reference::slug(&outcome.refinement.prompt);
    let out = a
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("learn").join(&name));
    std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
    let session_path = out.join("session.mcap");
    let _ = std::fs::remove_file(&session_path);
    let mut bag = Session::new(&session_path)?;
    let job = Job {
        outcome,
        init,
        name,
        out,
        conversation,
        roots,
    };
    record_refinement(&mut bag, &a.command, &job)?;
    p.pb.println(format!(
        "prompt: \"{}\"; closest trained skill: {}",
        job.prompt(),
        match (&job.outcome.closest, &job.init) {
            (Some(e), Some(_)) => format!("\"{}\" ({}), warm start", e.prompt, e.name),
            (Some(e), None) => format!("\"{}\" (not used: --no-warm-start)", e.prompt),
            _ => "none, training from scratch".into(),
        }
    ));
    Ok((job, bag))
}

/// The refine stage's messages: `/command`, `/motion_prompt` and `/refine_status`.
fn record_refinement(bag: &mut Session, command: &str, job: &Job) -> anyhow::Result<()> {
    let r = &job.outcome.refinement;
    bag.write(
        &topics::COMMAND,
        &msgs::std_msgs::String {
            data: command.to_string(),
        },
    )?;
    bag.write(
        &topics::MOTION_PROMPT,
        &msgs::wia_msgs::MotionPrompt {
            header: header(),
            request_id: LEARN_REQUEST_ID.into(),
            prompt: r.prompt.clone(),
        },
    )?;
    bag.write(
        &topics::REFINE_STATUS,
        &RefineResult {
            header: header(),
            request_id: LEARN_REQUEST_ID.into(),
            status: msgs::wia_msgs::RefineStatus::Refined.as_str().into(),
            message: String::new(),
            command: command.to_string(),
            prompt: r.prompt.clone(),
            has_closest: r.closest_prompt_in_history.is_some(),
            closest_prompt_in_history: r.closest_prompt_in_history.clone().unwrap_or_default(),
            init_checkpoint: job
                .init
                .as_ref()
                .map(|p| p.display().to_string())
                .unwrap_or_default(),
            motion_history: r.motion_history.clone(),
            backend: r.backend.clone(),
        },
    )
}

/// The human motion and where it came from.
struct Human {
    motion: Motion,
    source: String,
    /// What importing the user's motion file did (None without `--motion FILE`).
    import: Option<human_motion::ImportReport>,
}

/// Stage 2, text to motion (or the user's motion file).
fn generate_motion(p: &Pipeline, job: &Job, bag: &mut Session) -> anyhow::Result<Human> {
    p.stage(1, "generating the human motion");
    let human = match &p.motion_file {
        Some(f) => {
            let i = crate::retarget::import(f, human_motion::FPS)?;
            p.pb.println(i.report.summary());
            Human {
                motion: i.motion,
                source: format!("motion file {} ({})", f.display(), i.report.format.name()),
                import: Some(i.report),
            }
        }
        None => {
            let actions = refine_chat::actions_for_prompt(job.prompt());
            let (motion, source) =
                human_motion_for(job.prompt(), actions.as_deref(), &p.a.motion, p.a.seed)?;
            Human {
                motion,
                source,
                import: None,
            }
        }
    };
    human.motion.save_npy(&job.out.join("human_motion.npy"))?;
    bag.write(
        &topics::HUMAN_MOTION,
        &text_to_motion::node::to_message(
            LEARN_REQUEST_ID,
            job.prompt(),
            &human.motion,
            Time::now(),
        ),
    )?;
    p.pb.println(format!(
        "human motion: {} frames ({:.1} s) from {}",
        human.motion.num_frames(),
        human.motion.duration_s(),
        human.source
    ));
    Ok(human)
}

/// The robot's reference motion, and where it is saved.
struct Reference {
    model: RobotModel,
    rt: retarget::Retargeted,
    path: PathBuf,
}

impl Reference {
    /// The length of an evaluation episode and of the run on the simulated Digit.
    fn seconds(&self) -> f64 {
        (self.rt.reference.frames.len() as f64 / self.rt.reference.fps).clamp(2.0, 10.0)
    }
}

/// Stage 3, retarget the human motion onto Digit.
fn retarget_onto_digit(
    p: &Pipeline,
    job: &Job,
    human: &Human,
    bag: &mut Session,
) -> anyhow::Result<Reference> {
    p.stage(2, "retargeting onto Digit");
    let model = RobotModel::digit();
    let retargeter = retarget::Retargeter::new(&model, retarget::RetargetConfig::default())?;
    let rt = retargeter.retarget(
        &human.motion,
        Some(job.prompt()),
        Provenance {
            created_by: format!("wia learn {}", env!("CARGO_PKG_VERSION")),
            source: Some(human.source.clone()),
            source_sha256: p
                .motion_file
                .as_ref()
                .map(|f| std::fs::read(f).map(|b| retarget::sha256_hex(&b)))
                .transpose()?,
            notes: vec![format!("command: {}", p.a.command)],
        },
    )?;
    let path = job.out.join("reference.ref.json");
    rt.reference.save(&path)?;
    retarget::draw::draw_frames(&model, &rt, 5, &job.out.join("motion_frames.png"))?;
    bag.write(
        &topics::REFERENCE_TRAJECTORY,
        &retarget::ros::joint_trajectory(&rt.reference, Time::now()),
    )?;
    Ok(Reference { model, rt, path })
}

/// The trained skill.
struct Trained {
    trainer: Trainer,
    checkpoint: PathBuf,
    /// The warm start kept the parent's actor but for its output layer.
    reset_head: bool,
    shared: std::sync::Arc<digit_sim::SimShared>,
}

/// Stage 4, train. Measured (README, "The paper's warm-start result"): when the closest
/// skill is the same skill (kick → kick slowly) the parent's whole actor is the best start
/// (12–18× fewer steps than from scratch); when it is another skill of the family (raise
/// hand → wave) the parent's output layer hurts (2× more steps) and a fresh one pays
/// (1.6–2.7× fewer).
fn train_skill(
    p: &Pipeline,
    job: &Job,
    reference: &Reference,
    bag: &mut Session,
) -> anyhow::Result<Trained> {
    p.stage(3, "training");
    let reset_head = job.init.is_some() && !closest_is_same_skill(job);
    if job.init.is_some() {
        p.pb.println(if reset_head {
            "warm start: another skill of the same kind, so the actor gets a fresh output layer"
        } else {
            "warm start: the same skill, so the whole actor is kept"
        });
    }
    let shared =
        digit_sim::SimShared::new(reference.model.clone(), digit_sim::SimConfig::default())?;
    let prepared =
        PreparedReference::load(&reference.path, &shared.model, &shared.motors.state_index)?;
    let cfg = TrainConfig {
        envs: p.a.envs,
        threads: p.a.threads,
        seed: p.a.seed,
        total_steps: p.a.budget_steps,
        warm_start_reset_actor_head: reset_head,
        ..TrainConfig::default()
    };
    let run_dir = job.out.join("run");
    set_aside_stale_run(&run_dir, &prepared.sha256)?;
    let mut trainer = Trainer::new(
        cfg,
        prepared,
        &reference.path.display().to_string(),
        &run_dir,
        job.init.as_deref(),
        &job.name,
    )?;
    let checkpoint = train_recording_progress(p, job, &mut trainer, bag)?;
    let curve = run_dir.join("reward_curve.png");
    if curve.is_file() {
        std::fs::copy(&curve, job.out.join("reward_curve.png"))?;
    }
    Ok(Trained {
        trainer,
        checkpoint,
        reset_head,
        shared,
    })
}

/// Whether the closest skill does the same skills as the prompt (kick → kick slowly).
fn closest_is_same_skill(job: &Job) -> bool {
    let skills_of = |p: &str| {
        refine_chat::actions_for_prompt(p)
            .map(|acts| acts.iter().map(|x| x.skill()).collect::<Vec<_>>())
    };
    job.outcome.closest.as_ref().is_some_and(|e| {
        skills_of(&e.prompt).is_some() && skills_of(&e.prompt) == skills_of(job.prompt())
    })
}

/// Trains to the budget, showing the progress and recording `/train_progress`; returns
/// the final checkpoint.
fn train_recording_progress(
    p: &Pipeline,
    job: &Job,
    trainer: &mut Trainer,
    bag: &mut Session,
) -> anyhow::Result<PathBuf> {
    let budget = p.a.budget_steps;
    let mut progress_err = None;
    let outcome = trainer.train_with(true, &mut |m| {
        p.pb.set_position(300 + (100 * m.steps / budget).min(100));
        p.pb.set_message(format!(
            "training: {} / {budget} steps ({:.0}/s), task reward {:.3}, falls {:.2}, assist {:.2}",
            m.steps, m.steps_per_s, m.task_reward, m.fall_frac, m.assist_scale
        ));
        if let Err(e) = bag.write(
            &topics::TRAIN_PROGRESS,
            &TrainProgress {
                header: header(),
                request_id: LEARN_REQUEST_ID.into(),
                skill_name: job.name.clone(),
                state: msgs::wia_msgs::TrainState::Running.as_str().into(),
                steps: m.steps,
                budget_steps: budget,
                mean_reward: m.task_reward,
                tracking_error_m: f64::NAN,
                fall_fraction: m.fall_frac,
                message: String::new(),
            },
        ) {
            progress_err.get_or_insert(e);
        }
        ControlFlow::Continue(())
    })?;
    if let Some(e) = progress_err {
        return Err(e);
    }
    Ok(outcome.checkpoint)
}

/// Stage 5, evaluate the trained skill.
fn evaluate_skill(
    p: &Pipeline,
    reference: &Reference,
    trained: &Trained,
) -> anyhow::Result<EvalResult> {
    p.stage(4, "evaluating");
    let opts = trainer::eval::EvalOptions {
        episodes: 4,
        seconds: reference.seconds(),
        threads: p.a.threads,
        seed: p.a.seed,
        ..Default::default()
    };
    Ok(trainer::eval::evaluate_with(
        &trained.checkpoint,
        Some(&reference.path),
        &opts,
    )?)
}

/// Stage 6, run the skill on the simulated Digit through the policy runner (rollout.mcap,
/// skill.gif).
fn run_on_digit(
    p: &Pipeline,
    job: &Job,
    reference: &Reference,
    trained: &Trained,
) -> anyhow::Result<RunReport> {
    p.stage(5, "running on the simulated Digit");
    let rollout_path = job.out.join("rollout.mcap");
    let _ = std::fs::remove_file(&rollout_path);
    let policy =
        trainer::policy::Policy::load(&trained.checkpoint, Some(&reference.path), &trained.shared)?;
    Ok(policy_runner::local::run_local(
        trained.shared.clone(),
        policy,
        policy_runner::ControllerConfig::default(),
        reference.seconds(),
        policy_runner::local::RunFiles {
            bag: Some(&rollout_path),
            gif: Some(&job.out.join("skill.gif")),
        },
    )?)
}

/// Whether the skill was learned, and where the library keeps it.
struct Library {
    learned: bool,
    /// Why it was not learned, and how to go on.
    not_learned: Option<String>,
    skill_dir: Option<PathBuf>,
}

/// Stage 7, add the skill to the library (when it is learned, or `--keep-unlearned`),
/// record the conversation's turn and `/skill_ready`, and finish the session bag.
fn add_to_library(
    p: &Pipeline,
    job: &Job,
    trained: &Trained,
    eval: &EvalResult,
    rollout: &RunReport,
    mut bag: Session,
) -> anyhow::Result<Library> {
    // The bar: no fall in evaluation and none on the simulated Digit. A run that misses it
    // stays a resumable run in `out/run` and does not become anyone's closest skill.
    let learned = eval.fall_rate == 0.0 && !rollout.fell;
    let not_learned = (!learned).then(|| not_learned_message(&trained.trainer, eval, rollout));
    let skill_dir = if p.a.no_library || (!learned && !p.a.keep_unlearned) {
        None
    } else {
        let local = job
            .roots
            .iter()
            .find(|(_, origin)| *origin == "local")
            .map(|(p, _)| p.clone())
            .context("no local skill root")?;
        Some(copy_into_library(&trained.checkpoint, &local, &job.name)?)
    };
    if p.motion_file.is_none() && (learned || skill_dir.is_some()) {
        session::record(&job.conversation, &job.outcome)?;
    }
    bag.write(
        &topics::SKILL_READY,
        &SkillReady {
            header: header(),
            request_id: LEARN_REQUEST_ID.into(),
            skill_name: job.name.clone(),
            prompt: job.prompt().to_string(),
            checkpoint: skill_dir
                .as_ref()
                .unwrap_or(&trained.checkpoint)
                .display()
                .to_string(),
            steps: trained.trainer.steps(),
            fall_rate: eval.fall_rate,
            tracking_error_m: eval.tracking_error_m,
        },
    )?;
    bag.bag.finish()?;
    p.pb.set_position(600);
    p.pb.finish_and_clear();
    Ok(Library {
        learned,
        not_learned,
        skill_dir,
    })
}

/// Why a skill missed the bar, and the budget that would likely make it.
fn not_learned_message(trainer: &Trainer, eval: &EvalResult, rollout: &RunReport) -> String {
    let per_s = trainer.steps() as f64 / trainer.manifest.wall_s.max(1e-9);
    format!(
        "not learned: it fell in {:.0} % of evaluation episodes{} after {} steps; resume it with \
         a larger budget, e.g. `--budget-steps {}` (about {:.0} min at this run's {:.0} steps/s)",
        100.0 * eval.fall_rate,
        if rollout.fell {
            " and on the simulated Digit"
        } else {
            ""
        },
        trainer.steps(),
        // Ten times what ran (a budget below one iteration still runs one).
        10 * trainer.steps(),
        9.0 * trainer.steps() as f64 / per_s / 60.0,
        per_s
    )
}

/// Everything the stages made, for the summary.
struct Learned {
    job: Job,
    human: Human,
    reference: Reference,
    trained: Trained,
    eval: EvalResult,
    rollout: RunReport,
    library: Library,
}

impl Learned {
    /// Writes summary.json, prints the summary, and fails when the skill was not learned.
    fn finish(self, p: &Pipeline) -> anyhow::Result<()> {
        let summary = self.summary(p);
        wia_runtime::bag::write_atomically(
            &self.job.out.join("summary.json"),
            serde_json::to_string_pretty(&summary)?.as_bytes(),
        )?;
        if p.a.json {
            println!("{summary}");
        } else {
            self.print(p);
        }
        if let Some(why) = self.library.not_learned {
            bail!("{why}");
        }
        Ok(())
    }

    /// summary.json (and `--json`'s object).
    fn summary(&self, p: &Pipeline) -> serde_json::Value {
        let (r, rt, trainer) = (
            &self.job.outcome.refinement,
            &self.reference.rt,
            &self.trained.trainer,
        );
        json!({
            "command": p.a.command,
            "prompt": r.prompt,
            "closest_prompt_in_history": r.closest_prompt_in_history,
            "motion_history": r.motion_history,
            "backend": r.backend,
            "init_checkpoint": self.job.init,
            "warm_start_reset_actor_head": self.trained.reset_head,
            "motion_source": self.human.source,
            "import": self.human.import,
            "retarget": {
                "frames": rt.report.frames,
                "ee_error_mean_m": rt.report.ee_error_mean_m,
                "ee_error_max_m": rt.report.ee_error_max_m,
                "joint_limit_violations": rt.report.joint_limit_violations,
            },
            "train": {
                "steps": trainer.steps(),
                "wall_s": trainer.manifest.wall_s,
                "last": trainer.manifest.history.last(),
            },
            "eval": self.eval,
            "rollout": self.rollout,
            "learned": self.library.learned,
            "not_learned": self.library.not_learned,
            "skill": self.job.name,
            "skill_dir": self.library.skill_dir,
            "checkpoint": self.trained.checkpoint,
            "out": self.job.out,
            "files": ["reference.ref.json", "human_motion.npy", "motion_frames.png", "reward_curve.png", "skill.gif", "session.mcap", "rollout.mcap", "summary.json", "run/"],
            "wall_s": p.wall.elapsed().as_secs_f64(),
        })
    }

    /// The summary as text.
    fn print(&self, p: &Pipeline) {
        let eval = &self.eval;
        println!(
            "{} \"{}\" in {:.0} s: {} steps{}; evaluation: falls {:.0}%, right-hand tracking {:.1} cm, style {:.2}; \
             on the simulated Digit: {}; files in {}",
            if self.library.learned {
                "learned"
            } else {
                "trained (not learned)"
            },
            self.job.prompt(),
            p.wall.elapsed().as_secs_f64(),
            self.trained.trainer.steps(),
            if self.job.init.is_some() {
                " (warm start)"
            } else {
                ""
            },
            100.0 * eval.fall_rate,
            100.0 * eval.tracking_error_m,
            eval.style_reward,
            if self.rollout.fell {
                "fell"
            } else {
                "stayed up"
            },
            self.job.out.display()
        );
        if let Some(d) = &self.library.skill_dir {
            println!(
                "added to the skill library: {} (see `wia skills`)",
                d.display()
            );
        }
    }
}

/// With the user's own motion the command names it as given: the refiner, without recording
/// a turn, only finds the closest trained skill to warm-start from (none when it cannot
/// refine the command).
fn user_motion_outcome(
    refiner: &mut dyn refine_chat::Refiner,
    command: &str,
    conversation: &Path,
    roots: &[(PathBuf, &str)],
) -> anyhow::Result<session::Outcome> {
    let name = command.trim();
    anyhow::ensure!(
        !name.is_empty(),
        "with --motion FILE the command names the skill: give a prompt or a name"
    );
    let mut o = session::turn(refiner, name, conversation, roots, false).unwrap_or_else(|e| {
        tracing::warn!("no closest skill for \"{name}\" ({e}): training from scratch");
        session::Outcome {
            command: name.to_string(),
            refinement: refine_chat::Refinement {
                prompt: name.to_string(),
                closest_prompt_in_history: None,
                motion_history: Vec::new(),
                backend: refiner.name().to_string(),
            },
            closest: None,
            previous_prompt: None,
        }
    });
    let r = &mut o.refinement;
    if let Some(last) = r.motion_history.last_mut().filter(|l| **l == r.prompt) {
        *last = name.to_string();
    }
    r.prompt = name.to_string();
    Ok(o)
}

/// Text-to-motion samples (seeds `seed`, `seed + 1`, …) that `auto` checks before it falls
/// back to the procedural generator: 8, because a skill that passes its check in 47 % of
/// samples (the wave) then fails all of them 0.6 % of the time (4: 8 %; the main job's prompt
/// needed 6 with the shipped model).
const T2M_SAMPLES: u64 = 8;

/// The human motion for `prompt`: from the text-to-motion model, or rendered by the corpus
/// generator from the prompt's actions (`procedural`, or `auto` when none of
/// [`T2M_SAMPLES`] samples of the model passes the prompt's semantic check). Returns the
/// motion and where it came from.
fn human_motion_for(
    prompt: &str,
    actions: Option<&[human_motion::corpus::Action]>,
    source: &str,
    seed: u64,
) -> anyhow::Result<(Motion, String)> {
    let procedural = |why: &str| -> anyhow::Result<(Motion, String)> {
        let acts = actions.with_context(|| {
            format!("no procedural motion for \"{prompt}\": the prompt names no known skill")
        })?;
        Ok((
            human_motion::corpus::motion_of(acts, seed),
            format!("procedural corpus generator{why}"),
        ))
    };
    if source == "procedural" {
        return procedural("");
    }
    let t2m = text_to_motion::T2m::load_cpu(
        &text_to_motion::default_model_dir(),
        &text_to_motion::text::default_dir(),
    )
    .context("loading the text-to-motion model")?;
    let generate = |seed: u64| {
        t2m.generate(
            prompt,
            &text_to_motion::GenerateOptions {
                seed,
                seconds: None,
                temperature: 1.0,
                top_k: 10,
            },
        )
    };
    if source == "t2m" {
        return Ok((generate(seed)?.motion, "text-to-motion model".into()));
    }
    // auto: keep the model's motion only when it does what the prompt says.
    let Some(acts) = actions else {
        return Ok((
            generate(seed)?.motion,
            "text-to-motion model (no semantic check for this prompt)".into(),
        ));
    };
    let check = |m: &Motion| {
        if acts.len() == 1 {
            human_motion::checks::check_action(&acts[0], m)
        } else {
            let parts: Vec<_> = acts.iter().map(|a| (a.skill(), a.side())).collect();
            human_motion::checks::check_sequence(&parts, m)
        }
    };
    // Samples differ by seed; a few tries (≈ 50 ms each) pass far more often than one.
    let mut last_failure = String::new();
    for k in 0..T2M_SAMPLES {
        let g = generate(seed + k)?;
        let c = check(&g.motion);
        if c.passed {
            return Ok((
                g.motion,
                format!(
                    "text-to-motion model (sample {} of {T2M_SAMPLES}, passed {})",
                    k + 1,
                    c.name
                ),
            ));
        }
        last_failure = format!("{}: {}", c.name, c.detail);
    }
    tracing::warn!(
        "{T2M_SAMPLES} text-to-motion samples fail the check (last: {last_failure}); using the procedural generator"
    );
    procedural(&format!(
        " ({T2M_SAMPLES} text-to-motion samples failed the semantic check; last: {last_failure})"
    ))
}

/// A run directory left by an earlier `learn` of the same prompt resumes only on the same
/// reference motion. When the motion changed (another text-to-motion model, sample or
/// retargeting), the old run is renamed `run.<its reference's sha256 prefix>` and a fresh one
/// starts: nothing is lost, and re-running the command works.
fn set_aside_stale_run(run_dir: &Path, sha256: &str) -> anyhow::Result<()> {
    let Ok(old) = trainer::checkpoint::load(run_dir) else {
        return Ok(());
    };
    let old_sha = old.manifest.reference_sha256;
    if old_sha == sha256 {
        return Ok(());
    }
    let aside = run_dir.with_file_name(format!("run.{}", &old_sha[..old_sha.len().min(12)]));
    if aside.exists() {
        bail!(
            "{} was trained on another reference motion and {} exists already: remove one of them",
            run_dir.display(),
            aside.display()
        );
    }
    std::fs::rename(run_dir, &aside)
        .with_context(|| format!("moving {} aside", run_dir.display()))?;
    tracing::warn!(
        kept = %aside.display(),
        "the reference motion changed since the last run: kept the old run, training afresh"
    );
    Ok(())
}
