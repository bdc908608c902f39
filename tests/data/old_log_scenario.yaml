# The scenario of tests/data/old_log_json.mcap, a log written by the JSON-encoding log writer
# of balance-verifier 0.1.0 before the protobuf encoding, and of
# tests/data/log_stamped_from_zero.mcap, a protobuf log written before logs had a time zero
# (stamped from 0 ns) (both kept to test that old logs stay readable).
scenario:
  duration: 0.2 s
  seed: 7
  setpoint: {kind: sine, amplitude: 0.5 m, period: 15 s}
  push: {time: 0.05 s, force: 2 N, duration: 0.05 s}
