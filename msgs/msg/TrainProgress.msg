# Progress of one training request (the trainer node publishes one per PPO iteration).
# state: queued | running | done | cancelled | failed
std_msgs/Header header
string request_id
string skill_name
string state
uint64 steps
uint64 budget_steps
float64 mean_reward
float64 tracking_error_m
float64 fall_fraction
string message
