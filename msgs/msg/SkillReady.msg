# A trained skill was added to the skill library.
std_msgs/Header header
string request_id
string skill_name
string prompt
string checkpoint
uint64 steps
float64 fall_rate
float64 tracking_error_m
