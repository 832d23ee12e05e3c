# refine_chat's answer to one command: the new motion prompt and the closest trained skill.
# has_closest is false when nothing in the history is similar enough (closest_prompt_in_history
# is then empty), as the paper's "None".
std_msgs/Header header
string command
string prompt
bool has_closest
string closest_prompt_in_history
string init_checkpoint
string[] motion_history
string backend
