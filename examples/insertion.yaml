# An insertion-like contact: the tool comes down slowly onto a stiff seat whose stiffness is
# known only to a decade (20 to 200 kN/m) and must press 5 N without exceeding 8 N. The spec
# is checked at both ends of the range and at their geometric mean. The wrist sensor at the
# flange feels the hand's weight; it is tared over 100 samples and the weight compensated.
robot: {builtin: panda}
contact: {stiffness: [2.0e4, 2.0e5], damping: 40, offset_m: 0.005, normal: [0, 0, -1]}
sensor: {noise_std_N: 0.05, delay_s: 0.001, mount: panda_link8, tare_samples: 100, compensate_tool: true}
controller:
  kind: ImpedanceControl
  gains: {K_Mp: 2.0, K_Dp: 200.0, K_Pp: 500.0}
desired_force_N: 5
motion: {approach: guarded, approach_speed_m_per_s: 0.01, contact_force_N: 1.0, ramp_time_s: 0.5}
sim: {duration: 2.5}
spec:
  peak_force_N: "< 8"
  steady_state_error_N: "< 0.2"
  settling_time_s: "< 1.5"
