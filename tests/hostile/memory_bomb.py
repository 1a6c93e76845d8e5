"""Memory bombs: a list that grows without end, and one enormous allocation."""


def forward_kinematics(r, L, phi_dot_l, phi_dot_r):
    hog = []
    while True:
        hog.append(bytearray(10_000_000))


def huge():
    return len(bytearray(10**12))
