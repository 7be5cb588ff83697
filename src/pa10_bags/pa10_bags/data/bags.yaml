# pa10_bags: every number of the bag layer and the recorder.
# Each entry names its source (docs/ARCHITECTURE.md, rosbag2 format).

bags:
  # rosbag2 Jazzy metadata format (rosbag2_storage/metadata_io.hpp): version 9, storage mcap.
  rosbag2_version: 9
  ros_distro: jazzy
  # MCAP chunk size [bytes]. A kill -9 loses at most the chunk in progress: 1 MiB is about
  # 1.5 s of the full 500 Hz graph (~0.7 MB/s), the same order as rosbag2's default (768 KiB + zstd).
  chunk_size_bytes: 1048576
  chunk_compression: zstd
  # QoS written into metadata.yaml when the publisher's own profile is unknown (rclpy defaults:
  # keep_last 10, reliable, volatile; infinite deadline/lifespan/lease as rosbag2 writes them).
  default_qos:
    history: keep_last
    depth: 10
    reliability: reliable
    durability: volatile
  # The experiment's configuration (issue 4 section 4): one std_msgs/String message of JSON on
  # this topic at the start of the bag, and the same JSON in metadata.yaml custom_data.
  config_topic: /experiment/config
  config_custom_data_key: pa10.config
  # QoS of the config topic: latched, as /robot_description is (one message, kept for late
  # subscribers). `pa10 bag play` publishes the configuration so, and `pa10 bag record` takes it
  # as the new bag's configuration; `ros2 bag play` replays it latched from these offered QoS.
  config_qos:
    history: keep_last
    depth: 1
    reliability: reliable
    durability: transient_local

recorder:
  # Subscription queue depth of every recorded topic: 20 s of a 500 Hz topic, so that a recorder
  # that falls behind for a moment never drops a sample (reliable QoS, keep_last; the publishers'
  # depth, pa10_graph.RECORDED_QOS_DEPTH, is the same).
  queue_depth: 10000
  # Period of the spin loop's stop checks (signals, duration, count) [s].
  spin_timeout_s: 0.05
  # While recording, the recorder waits this long (wall) after serving what was queued before it
  # waits again, so that each wake-up writes the messages of several 2 ms cycles instead of one or
  # two: the recorder's CPU in a lockstep graph, that shares 2 cores with it, is mostly its
  # wake-ups [s]. Far below what the queues hold (queue_depth); 0 = serve each message at once.
  batch_period_s: 0.01
  # Topics of the graph contract (docs/ARCHITECTURE.md, "ROS graph") and their types.
  graph_topics:
    /clock: rosgraph_msgs/msg/Clock
    /pa10/joint_states: sensor_msgs/msg/JointState
    /pa10/command: sensor_msgs/msg/JointState
    /pa10/reference: sensor_msgs/msg/JointState
    /pa10/gravity_estimate: geometry_msgs/msg/Vector3Stamped
    /platform/motion: trajectory_msgs/msg/MultiDOFJointTrajectory
    /platform/state: geometry_msgs/msg/PoseStamped
    /base/imu: sensor_msgs/msg/Imu
    /robot_description: std_msgs/msg/String
    /pa10/markers: visualization_msgs/msg/MarkerArray
  # Topics published transient-local (latched): the recorder reads them transient-local too, so
  # it gets the one message even when it subscribes after it was published.
  latched_topics: [/robot_description]
