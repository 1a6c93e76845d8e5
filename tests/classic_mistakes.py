"""The classic mistakes of the labs, shared by the in-process (test_labs) and isolated
(test_grading) checks: (lab, file in tests/mistakes/, test, mistake id, words the hint must use)."""

CLASSIC_MISTAKES = [
    (1, "lab1_swapped_r_d", "forward_kinematics", "swapped_r_d", "swapped"),
    (1, "lab1_swapped_r_d", "odometry_from_encoders", "swapped_r_d", "swapped"),
    (2, "lab2_alpha_book_sign", "pose_errors", "alpha_sign", "z axis into the table"),
    (2, "lab2_alpha_book_sign", "three_commands", "sign", "sign convention"),
    (2, "lab2_no_wrap", "pose_errors", "no_wrap", "wrap the angles into (−π, π]"),
    (2, "lab2_atan", "pose_errors", "atan", "math.atan2"),
    (2, "lab2_atan", "three_commands", "atan", "math.atan2"),
]
