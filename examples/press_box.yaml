# The Panda presses 10 N on the top face of a block (8 x 8 x 6 cm, 10 kN/m), 6 mm from its
# edge, under impedance control after a guarded approach, then slides 4 mm toward the edge, stopping with the tool's
# 2 mm sphere 2 mm short of it: on the face the block is the plane of its top, and the spec
# holds on MuJoCo's sphere-box contact as on ours (`--set sim.plant=mujoco`).
robot: {builtin: panda}
contact:
  shape: box
  box_half_extents_m: [0.04, 0.04, 0.03]
  box_center_offset_m: [-0.034, 0.0, 0.0]   # the block's +x edge 6 mm ahead of the tool along x
  stiffness: 1.0e4
  damping: 30
  offset_m: 0.01
  normal: [0, 0, -1]
sensor: {noise_std_N: 0.05}
controller: {kind: ImpedanceControl, gains: {K_Mp: 2.0, K_Dp: 200.0, K_Pp: 1000.0}}
desired_force_N: 10
motion: {approach: guarded, approach_speed_m_per_s: 0.02, contact_force_N: 1.0, ramp_time_s: 0.5,
         slide_m: [0.004, 0.0, 0.0], slide_start_s: 1.4, slide_time_s: 0.6}
sim: {duration: 2.5}
spec:
  final_force_N: "9.8..10.2"
  force_overshoot: "< 0.10"
  position_error_max_m: "< 0.005"
