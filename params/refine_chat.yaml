# Parameters of the refine_chat node (nodes/refine_chat/src/node.rs): command -> prompt,
# closest trained skill, train request.
#   cargo run --release -p refine_chat --features node --bin refine_chat -- --ros-args --params-file params/refine_chat.yaml
refine_chat:
  ros__parameters:
    backend: embedded          # embedded (offline rules + MiniLM) | openai (OpenAI-compatible server, falls back to embedded)
    base_url: ""               # "" = $WIA_LLM_BASE_URL or https://api.openai.com/v1 (Ollama: http://localhost:11434/v1)
    model: ""                  # "" = $WIA_LLM_MODEL or gpt-4o-mini; the key comes from $WIA_LLM_API_KEY / $OPENAI_API_KEY
    timeout_s: 30.0            # per chat request
    max_retries: 2             # chat retries before the embedded fallback answers
    budget_steps: 409600       # budget_steps of each train_request
    conversation: ""           # "" = $WIA_CONVERSATION or ~/.local/share/wia/conversation.json (shared with `wia refine`)
    similarity_threshold: 0.24 # least MiniLM cosine for a closest prompt (tuned on the dev dialogues)
    text_encoder_dir: ""       # "" = $WIA_TEXT_ENCODER_DIR or ~/.cache/wia/all-MiniLM-L6-v2
    skills_dir: ""             # "" = $WIA_SKILLS or ./skills
    local_skills_dir: ""       # "" = $WIA_LOCAL_SKILLS or ~/.local/share/wia/skills
    repeat_window_s: 3.0       # the same command again within this many seconds of its last copy is one command (0: off)
    max_commands_per_minute: 30 # new commands accepted per minute (repeats do not count; 0: no limit); more are refused (rate_limited)
    max_queued: 8              # commands waiting while one is refined; more fail at once (queue full)
    reference_timeout_s: 60.0  # a request whose reference motion has not arrived by then fails
    trainer_ack_timeout_s: 10.0 # a train request the trainer has not answered by then fails
