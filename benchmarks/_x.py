import sys, time
from trailersim.scenario import load_scenario
from trailersim.runs.single import run_engine
from trailersim.outputs.ros import write_mcap
sc = load_scenario(sys.argv[1], {"duration_s": float(sys.argv[2])})
traces = {e: run_engine(sc, e).trace for e in ("kinematic", "physics")}
t0 = time.perf_counter()
write_mcap("/tmp/u/run.mcap", sc, traces)
import os
print("rows", [len(t.data) for t in traces.values()], "write", time.perf_counter() - t0, "s", os.path.getsize("/tmp/u/run.mcap"), "bytes")
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
with open("/tmp/u/run.mcap", "rb") as fh:
    r = make_reader(fh, decoder_factories=[DecoderFactory()])
    counts = {}
    for schema, channel, message, msg in r.iter_decoded_messages():
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
        if channel.topic == "/physics/joint_states" and counts[channel.topic] == 5: print(msg)
    print(counts)
