"""The wire contract of the clutch-hil suite in one place (QoS, stamps, CDR codecs, node
parameter tables, the main() every node uses, optional real-time scheduling)."""
