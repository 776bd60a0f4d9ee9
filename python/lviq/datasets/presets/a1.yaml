# Unitree A1 in lviq's simulator layout (docs/recording_format.md). calibration.yaml beside a
# recording overrides robot, noise, extrinsics and intrinsics; the values here are the format's
# documented defaults and are only used when a recording comes without one.
name: a1
description: Unitree A1, lviq simulator layout (VLP-16, or Ouster-like, or Livox on /livox/lidar)
provenance: docs/recording_format.md (the simulator's contract); joints and links from a1.urdf
topics:
  imu: /imu/data
  lidar: [/velodyne_points, /livox/lidar]   # first one present is used
  cam0: /stereo/left/image_raw
  cam1: /stereo/right/image_raw
  cam0_info: /stereo/left/camera_info
  cam1_info: /stereo/right/camera_info
  joints: /joint_states
  ground_truth: /ground_truth/pose
robot:
  name: a1
  urdf: a1.urdf
  base_link: trunk
  imu_link: imu_link
  feet: [FR_foot, FL_foot, RR_foot, RL_foot]
  joints: [FR_hip_joint, FR_thigh_joint, FR_calf_joint, FL_hip_joint, FL_thigh_joint, FL_calf_joint,
           RR_hip_joint, RR_thigh_joint, RR_calf_joint, RL_hip_joint, RL_thigh_joint, RL_calf_joint]
noise:
  imu_rate_hz: 400
  accel_noise_density: 2.0e-3
  gyro_noise_density: 2.0e-4
  accel_random_walk: 3.0e-4
  gyro_random_walk: 2.0e-5
  gravity: 9.81
  joint_position_noise: 1.0e-3
  joint_velocity_noise: 2.0e-2
  # The simulator's feet are points that stay exactly where they land (no rolling, no flex): a
  # planted foot moves only by the leg model's own error, so 1 cm/s here, not the core's 5 cm/s
  # for a real rubber foot (docs/liko.md section 3 has the sweep over the built-in scenarios).
  stance_velocity_sigma: 0.01
lidar:
  model: vlp16
stereo_tolerance: 1.0e-3
