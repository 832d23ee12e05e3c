# Parameters of the trainer node (nodes/trainer/src/node.rs): trains skills on /train_request and
# as the action /train_skill (wia_msgs/action/TrainSkill).
#   cargo run --release -p trainer --features node --bin trainer -- --ros-args --params-file params/trainer.yaml
trainer:
  ros__parameters:
    skills_dir: ""                # "" = $WIA_LOCAL_SKILLS or ~/.local/share/wia/skills; a skill trains in <skills_dir>/<skill_name>
    reference_dir: references     # where the retarget node writes <prompt slug>.ref.json (its output_dir)
    default_budget_steps: 400000  # environment steps of a request with budget_steps 0
    max_budget_steps: 50000000    # a request asking for more is refused
    envs: 32                      # parallel environments of a new run (32 × 32-step rollouts = 1,024 steps per iteration)
    threads: 2                    # simulation threads (training and evaluation)
    eval_episodes: 4              # deterministic evaluation after training
    eval_seconds: 5.0             # length of each evaluation episode (s)
    seed: 1                       # seed of new runs and of the evaluation
    max_queued: 8                 # requests waiting behind the running job; one more is refused
    path_roots: []                # besides reference_dir, skills_dir and the skill library: where reference_path and init_checkpoint may point
    action_rpc_mapping: cyclone   # /train_skill's request framing: cyclone (clients on rmw_cyclonedds_cpp) or enhanced (rmw_fastrtps_cpp)
