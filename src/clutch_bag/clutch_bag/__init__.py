"""MCAP (rosbag2 Jazzy layout) recorder, player, re-simulation and the inspect CLI for clutch-hil logs."""
