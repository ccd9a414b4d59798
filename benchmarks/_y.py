import sys
sys.path.insert(0, "tests")
from pathlib import Path
from trailersim.cli import main
from test_ros import read_mcap, _frames, _in_map, read_csv
main(["run", "scenarios/corridor.toml", "--duration", "1", "--mcap", "--out", "/tmp/u/c2", "--quiet"])
_, msgs = read_mcap(Path("/tmp/u/c2/run.mcap"))
fr = _frames(msgs, "kinematic", 0)
for k, v in fr.items(): print(k, v[0], v[1], v[2].as_euler("xyz"))
