"""Robot parameters (frozen records with units) and presets with published figures."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["EPUCK", "GRAVITY", "PRESETS", "RangeSensors", "Robot", "SPARKI", "TURTLEBOT3_BURGER", "get_robot"]


GRAVITY = 9.81  # [m/s²]


@dataclass(frozen=True)
class RangeSensors:
    """A ring of range sensors: bearings in the robot frame [rad] and maximum range [m]."""

    angles: tuple[float, ...]
    max_range: float


@dataclass(frozen=True)
class Robot:
    """A differential-drive robot. The footprint is a disc centred on the axle midpoint."""

    name: str
    wheel_radius: float  # r [m]
    axle_length: float  # d, wheel to wheel [m]
    max_wheel_speed: float  # [rad/s]
    max_wheel_accel: float  # [rad/s²]
    mass: float  # [kg]
    radius: float  # footprint radius [m]
    wheel_friction: float  # wheel–floor friction coefficient μ [-]
    encoder_ticks_per_rev: float  # encoder resolution [ticks/rev]
    wheel_width: float = 0.004  # for drawing [m]
    ir: RangeSensors = field(default_factory=lambda: RangeSensors((), 0.0))
    lidar_beams: int = 36
    lidar_range: float = 2.0  # [m]
    source: str = ""

    @property
    def max_speed(self) -> float:
        """Top forward speed [m/s] with both wheels at the limit."""
        return self.wheel_radius * self.max_wheel_speed

    @property
    def max_yaw_rate(self) -> float:
        """Top spin rate in place [rad/s]."""
        return 2.0 * self.wheel_radius * self.max_wheel_speed / self.axle_length

    @property
    def wheel_friction_force(self) -> float:
        """Friction limit of one wheel contact [N]: μ·m·g shared by the two drive wheels."""
        return self.wheel_friction * self.mass * GRAVITY / 2.0

    def describe(self) -> str:
        return (
            f"{self.name}: r = {self.wheel_radius * 1000:.1f} mm, d = {self.axle_length * 1000:.1f} mm, "
            f"max {self.max_wheel_speed:.2f} rad/s ({self.max_speed:.3f} m/s), "
            f"footprint ⌀ {2000 * self.radius:.0f} mm, {self.mass:.2f} kg"
        )


def _deg(*angles: float) -> tuple[float, ...]:
    return tuple(math.radians(a) for a in angles)


# The presets below share one shape on purpose: each is data (one Robot(...) with its sources).

# e-puck (GCtronic / EPFL). Wheel radius 20.5 mm, axle 52 mm, max 6.28 rad/s (1000 steps/s of
# the stepper, 1000 steps per wheel revolution), diameter 70 mm, mass about 150 g, eight IR
# proximity sensors with a useful range of about 7 cm. Sources: Webots e-puck documentation
# (cyberbotics.com/doc/guide/epuck) and the GCtronic e-puck wiki (www.gctronic.com/doc).
# The IR bearings are those of the Webots model (ps0…ps7), counter-clockwise from forward.
# Maximum acceleration is not published; 60 rad/s² (full speed in about 0.1 s) is our choice.
EPUCK = Robot(
    name="e-puck",
    wheel_radius=0.0205,
    axle_length=0.052,
    max_wheel_speed=6.28,
    max_wheel_accel=60.0,
    mass=0.15,
    radius=0.035,
    wheel_friction=0.8,
    encoder_ticks_per_rev=1000,
    ir=RangeSensors(_deg(-17, -49, -90, -150, 150, 90, 49, 17), 0.07),
    lidar_range=2.0,
    source="Webots e-puck guide; GCtronic e-puck wiki",
)

# Sparki (ArcBotics), the robot of the CSCI 3302 IK lab. Wheel radius 30 mm (rounded up from the
# 25 mm tyre), axle 85.7 mm and top speed 0.0278 m/s are the constants of the course's Sparki lab
# code; 0.0278/0.03 = 0.927 rad/s. Stepper 28BYJ-48 with 4096 half-steps per output revolution.
# Footprint about 10 cm; mass about 300 g (ArcBotics product page).
SPARKI = Robot(
    name="sparki",
    wheel_radius=0.03,
    axle_length=0.0857,
    max_wheel_speed=0.0278 / 0.03,
    max_wheel_accel=10.0,
    mass=0.30,
    radius=0.05,
    wheel_friction=0.7,
    encoder_ticks_per_rev=4096,
    ir=RangeSensors(_deg(0.0), 0.5),  # one ultrasonic ranger on the nose, about 50 cm
    lidar_range=2.0,
    source="CSCI 3302 Sparki lab constants; ArcBotics Sparki documentation",
)

# TurtleBot3 Burger (ROBOTIS). Wheel radius 33 mm, wheel separation 160 mm, max linear speed
# 0.22 m/s → 6.67 rad/s, mass 1 kg, footprint radius 105 mm (navigation config), Dynamixel
# XL430 encoders with 4096 ticks/rev, LDS-01 lidar 360° with 3.5 m range.
# Source: ROBOTIS TurtleBot3 e-Manual, specifications, and turtlebot3_description.
TURTLEBOT3_BURGER = Robot(
    name="turtlebot3-burger",
    wheel_radius=0.033,
    axle_length=0.160,
    max_wheel_speed=0.22 / 0.033,
    max_wheel_accel=20.0,
    mass=1.0,
    radius=0.105,
    wheel_friction=0.8,
    encoder_ticks_per_rev=4096,
    wheel_width=0.018,
    ir=RangeSensors((), 0.0),
    lidar_beams=72,
    lidar_range=3.5,
    source="ROBOTIS TurtleBot3 e-Manual",
)

PRESETS: dict[str, Robot] = {robot.name: robot for robot in (EPUCK, SPARKI, TURTLEBOT3_BURGER)}


def get_robot(name: str) -> Robot:
    """A preset by name (case-insensitive; 'epuck' and 'turtlebot3' are accepted too)."""
    key = name.strip().lower()
    aliases = {"epuck": "e-puck", "turtlebot3": "turtlebot3-burger", "burger": "turtlebot3-burger"}
    key = aliases.get(key, key)
    if key not in PRESETS:
        raise KeyError(f"unknown robot {name!r}: expected one of {', '.join(PRESETS)}")
    return PRESETS[key]
