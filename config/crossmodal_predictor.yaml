# crossmodal_predictor parameters (ros__parameters). Every key is documented in README.md.
/**:
  ros__parameters:
    use_sim_time: false
    # Topic names are not parameters: rename them by remapping (--ros-args -r FROM:=TO, the
    # launch file's *_topic arguments); the node's names are in README.md ("Topics").
    inputs:
      tracked_objects_type: "visualization_msgs/msg/MarkerArray"
      semantic: true
    outputs:
      overlay: false
      predicted_objects: false
    cycle:
      trigger: "tracks"
      timer_period_s: 0.1
      torch_threads: 1
      helper_thread: true
      diagnostics_period_s: 0.5
    health:
      lidar_timeout_s: 0.45
      lidar_degraded_timeout_s: 1.6
      camera_timeout_s: 0.45
      semantic_timeout_s: 0.5
      tracks_timeout_s: 0.5
      odometry_timeout_s: 0.5
      min_points: 500
      max_nonfinite_fraction: 0.5
      startup_grace_s: 1.0
      stats_window_s: 5.0
    branch:
      hysteresis_s: 1.0
      min_dwell_s: 1.5
      rgb: true
    markers:
      lifetime_s: 0.5
      line_width_m: 0.2
      height_m: 0.3
      max_modes: 6
    extrinsics:
      lidar_xyz_m: [1.0, 0.0, 1.8]
      lidar_rpy_rad: [0.0, 0.0, 0.0]
      camera_xyz_m: [1.6, 0.0, 1.5]
      camera_rpy_rad: [0.0, 0.0, 0.0]
      lidar_frame_id: "lidar"
      camera_frame_id: "camera_front_optical"
    model:
      checkpoint: ""
      num_samples: 20
      kinematic_handoff: true
      torchscript: true
