# refine_chat's answer to one command: the new motion prompt and the closest trained skill.
# has_closest is false when nothing in the history is similar enough (closest_prompt_in_history
# is then empty), as the paper's "None".
# request_id follows the command through /motion_prompt, /human_motion, /reference_ready,
# /train_request and /skill_ready. status is one of:
#   refined     the command was refined; the motion prompt is out, its reference is awaited
#   repeat      the same command again within the repeat window: no new request (request_id
#               is the one it repeats)
#   queued      the reference is ready; waiting for the running training job to finish
#   training    the train request is out
#   superseded  a newer command's request replaced this one before it trained
#   done        the trainer announced the skill on /skill_ready
#   failed      message says why (refinement, reference timeout, retarget or trainer failure)
# Messages other than refined carry only header, request_id, command, prompt, status, message.
std_msgs/Header header
string request_id
string status
string message
string command
string prompt
bool has_closest
string closest_prompt_in_history
string init_checkpoint
string[] motion_history
string backend
