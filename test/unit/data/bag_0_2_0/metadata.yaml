rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration:
    nanoseconds: 1000
  starting_time:
    nanoseconds_since_epoch: 1700000000000000000
  message_count: 2
  topics_with_message_count:
  - topic_metadata:
      name: /hand_grip/evaluations
      type: hand_grip_msgs/msg/GripEvaluation
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 100
        reliability: reliable
        durability: volatile
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_f13d23ba72a35b3a77692b3fe87ec36ad02ea1b2ab1aef1f0a1666e009dead81
    message_count: 1
  - topic_metadata:
      name: /hand_grip/find_max_force/outcome
      type: hand_grip_msgs/msg/SearchOutcome
      serialization_format: cdr
      offered_qos_profiles:
      - history: keep_last
        depth: 1
        reliability: reliable
        durability: transient_local
        deadline:
          sec: 9223372036
          nsec: 854775807
        lifespan:
          sec: 9223372036
          nsec: 854775807
        liveliness: automatic
        liveliness_lease_duration:
          sec: 9223372036
          nsec: 854775807
        avoid_ros_namespace_conventions: false
      type_description_hash: RIHS01_45156dae3ae563d70081f4c7912269db131b5c0cccf47239849bc410acacf21c
    message_count: 1
  compression_format: ''
  compression_mode: ''
  relative_file_paths:
  - bag_0_2_0_0.mcap
  files:
  - path: bag_0_2_0_0.mcap
    starting_time:
      nanoseconds_since_epoch: 1700000000000000000
    duration:
      nanoseconds: 1000
    message_count: 2
  custom_data: null
  ros_distro: jazzy
