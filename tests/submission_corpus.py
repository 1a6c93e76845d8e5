"""The realistic submission corpus (tests/corpus/): for each file, the mistakes the grader must
name — no more, no fewer — and the band its score must fall in (public tests, `sandbox lab check`).

``CLOSED_LOOP``: (lab, file, the diagnoses of sandbox.grading.diagnosis, its place in the
ranking, (lowest, highest) score of the public tests: lab 3 of 65 points, lab 4 of 90).
``FUNCTIONS``: (lab, file, {test: the catalogue mistake its function check must name first},
(lowest, highest) score: lab 1 of 90, lab 2 of 85).
"""

# the ranking: the reference > good_but_slow > position_only > nowhere (0); "" for the others
CLOSED_LOOP = [
    (3, "lab3_eta_flipped_atan", ("eta_sign", "atan"), "", (0, 20)),
    (3, "lab3_eta_dropped_clip", ("eta_dropped", "clipping"), "", (0, 20)),
    (3, "lab3_book_alpha_constant_speed", ("alpha_sign",), "nowhere", (0, 0)),
    (3, "lab3_ik_times_r_no_wrap", ("no_wrap", "ik_times_r"), "nowhere", (0, 0)),
    (3, "lab3_stop_short", ("stop_radius",), "", (25, 45)),
    (3, "lab3_rocking", ("alpha_eta_fight",), "", (15, 40)),
    (3, "lab3_full_speed_circles", ("eta_dropped", "no_slowdown", "xdot_dominates"), "", (8, 30)),
    (3, "lab3_good_but_slow", (), "good_but_slow", (55, 64.99)),
    (3, "lab3_position_only", ("eta_dropped",), "position_only", (35, 52)),
    (3, "lab3_never_moves", ("never_moves",), "nowhere", (0, 0)),
    (3, "lab3_full_axle_no_slowdown", ("ik_full_axle", "no_slowdown"), "", (45, 64)),
    (3, "lab3_clip_uncapped", ("clipping",), "", (40, 60)),
    (3, "lab3_clip_capped", ("clipping",), "", (55, 63)),
    (3, "lab3_stop_overwritten", ("never_stops",), "", (35, 52)),
    (4, "lab4_never_switches", ("eta_dropped", "never_switched"), "nowhere", (0, 0)),
    (4, "lab4_index_not_kept", ("never_switched",), "nowhere", (0, 0)),
    (4, "lab4_heading_everywhere", ("heading_demanded",), "", (70, 85)),
    (4, "lab4_straight_to_goal", ("stuck_against_obstacle", "skipped_waypoints"), "", (5, 30)),
    (4, "lab4_big_radius", ("stuck_against_obstacle", "skipped_waypoints"), "", (35, 60)),
    (4, "lab4_good_but_slow", (), "good_but_slow", (80, 89.99)),
    (4, "lab4_eta_flipped", ("eta_sign",), "", (35, 58)),
    (4, "lab4_none_crash", ("heading_demanded",), "nowhere", (0, 0)),
    (4, "lab4_clipping", ("clipping", "stuck_against_obstacle"), "nowhere", (0, 0)),
    (4, "lab4_never_moves", ("never_moves",), "nowhere", (0, 0)),
    (4, "lab4_position_only", ("eta_dropped",), "position_only", (38, 60)),
]

FUNCTIONS = [
    (1, "lab1_mirror_no_dt_degrees", {"forward_kinematics": "left_right", "robot_to_world": "inverse_T",
                                      "update_odometry": "no_dt", "odometry_from_encoders": "degrees"}, (0, 0)),
    (1, "lab1_half_axle_radians_no_2pi", {"forward_kinematics": "half_axle", "robot_to_world": "degrees",
                                          "odometry_from_encoders": "no_2pi"}, (20, 30)),
    (2, "lab2_full_axle_eta_last_turn", {"inverse_kinematics": "full_axle", "pose_errors": "eta_sign",
                                         "three_commands": "last_turn"}, (5, 20)),
    (2, "lab2_left_right_rho_squared_fast", {"inverse_kinematics": "left_right", "pose_errors": "rho_squared",
                                             "three_commands": "beyond_limit"}, (0, 0)),
]
