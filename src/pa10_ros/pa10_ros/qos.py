"""The QoS of the graph's recorded topics, one value for every node (docs/ARCHITECTURE.md)."""

# History depth of every publisher the recorder records: reliable delivery to a recorder that
# falls behind by up to 20 s of 500 Hz data loses nothing.
RECORDED_QOS_DEPTH = 10000
