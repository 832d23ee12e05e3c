# Parameters of the text_to_motion node (nodes/text_to_motion/src/node.rs).
text_to_motion:
  ros__parameters:
    model_dir: ""            # "" = the shipped models/t2m
    text_encoder_dir: ""     # "" = $WIA_TEXT_ENCODER_DIR or ~/.cache/wia/all-MiniLM-L6-v2
    output_dir: /tmp/wia/motions
    seed: 0                  # first prompt's seed; +1 per prompt
    seconds: 0.0             # 0 = the model ends the motion; else 0.2 s steps up to 10 s
    temperature: 1.0
    top_k: 10
    max_prompt_tokens: 64    # longer prompts are truncated with a warning
    max_queued: 8            # prompts waiting while one is generated; more are refused (logged)
