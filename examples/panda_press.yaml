# A Panda presses 15 N on a stiff table (50 kN/m) through a wrist sensor with 2 ms of delay
# and 0.2 N of noise, under impedance control with force measurement, approaching with a
# guarded move. The sensor sits at the flange and carries the hand (0.73 kg, from the robot
# model): its software tares it over the first 0.1 s, in free space, and removes the hand's
# weight. The spec is what the force loop must meet before it is deployed: at this approach
# speed (0.05 m/s) it overshoots the 10 % bound; `forcecontrol tune` finds the speed that meets
# it (docs/tasks.md, Tuning).
robot: {builtin: panda}
contact: {stiffness: 5.0e4, damping: 30, offset_m: 0.03, normal: [0, 0, -1]}
sensor: {delay_s: 0.002, noise_std_N: 0.2, mount: panda_link8, tare_samples: 100, compensate_tool: true}
controller: {kind: ImpedanceControl, gains: {K_Mp: 2.0, K_Dp: 200.0, K_Pp: 1000.0}}
desired_force_N: 15
motion: {approach: guarded, approach_speed_m_per_s: 0.05, contact_force_N: 2.0, ramp_time_s: 0.5}
sim: {duration: 2.5}
spec: {force_overshoot: "< 0.10", settling_time_s: "< 1.0", steady_state_error_N: "< 0.3", peak_force_N: "< 20"}
