"""The classic mistakes of the labs, shared by the in-process (test_labs) and isolated
(test_grading) checks: (lab, file in tests/mistakes/, test, mistake id, words the hint must use).

A function that builds on a wrong helper of the student's (update_odometry on forward_kinematics,
three_commands on pose_errors or inverse_kinematics) gets the helper's mistake, and its hint names
the helper ("your forward_kinematics")."""

CLASSIC_MISTAKES = [
    (1, "lab1_swapped_r_d", "forward_kinematics", "swapped_r_d", "swapped"),
    (1, "lab1_swapped_r_d", "odometry_from_encoders", "swapped_r_d", "swapped"),
    (1, "lab1_no_dt_xy", "update_odometry", "no_dt", "in x and y as in θ"),
    (1, "lab1_no_half", "forward_kinematics", "no_half", "mean of the two rim speeds"),
    (1, "lab1_no_half", "update_odometry", "no_half", "your forward_kinematics"),
    (2, "lab2_alpha_book_sign", "pose_errors", "alpha_sign", "z axis into the table"),
    (2, "lab2_alpha_book_sign", "three_commands", "alpha_sign", "your pose_errors"),
    (2, "lab2_ik_left_right", "three_commands", "left_right", "your inverse_kinematics"),
    (2, "lab2_eta_sign", "pose_errors", "eta_sign", "θ_g − θ_r"),
    (2, "lab2_eta_sign", "three_commands", "eta_sign", "your pose_errors"),
    (2, "lab2_no_wrap", "pose_errors", "no_wrap", "wrap the angles into (−π, π]"),
    (2, "lab2_atan", "pose_errors", "atan", "math.atan2"),
    (2, "lab2_atan", "three_commands", "atan", "math.atan2"),
]
