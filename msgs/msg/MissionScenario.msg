# The mission a stack flies, published once by the simulator on its latched ~/scenario topic
# (reliable, transient-local, depth 1): the other nodes take the scenario from it, so it is
# given to the simulator alone.

# Scenario name (the file's `name`).
string name

# The file the simulator read it from (absolute path on the simulator's machine).
string path

# The file's text (YAML, format: scenarios/README.md): what the other nodes parse.
string text

# Sample period [s] and the noise seed the simulator flies with.
float64 dt
int64 seed
