# A request to train (or continue training) a skill, as refine_chat sends it to the trainer.
# Empty strings mean "not given": reference_path empty = the reference motion the retarget node
# writes for this prompt; init_checkpoint empty = train from scratch.
std_msgs/Header header
string request_id
string skill_name
string prompt
string reference_path
string init_checkpoint
uint64 budget_steps
