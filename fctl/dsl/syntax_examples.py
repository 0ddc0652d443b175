"""Syntax errors explained by example: each message with bad inputs that should produce it.

The parser matches an error against these examples by the parser state it stopped in and the
token it stopped at (the technique of lark's ``match_examples``), so a message written once
covers every input that fails the same way. Every example is tested to produce its message
(tests/dsl/test_parse_errors.py), which also catches two messages claiming one state.
"""

from __future__ import annotations

SYNTAX_EXAMPLES: tuple[tuple[str, tuple[str, ...]], ...] = (
    (
        "a parameter is written name=value",
        ("serial d0", "serial d0 0.8", "parallel k1 until obstacle", "neighbour range"),
    ),
    (
        "a parameter needs a value after '='",
        ("serial d0=", "serial d0=="),
    ),
    (
        "'until' needs an event, e.g. 'until obstacle within 0.5'",
        ("serial until", "serial until then parallel", "serial until 5s"),
    ),
    (
        "'for' needs a duration, e.g. 'for 20s'",
        ("serial for", "serial for then parallel", "serial for long"),
    ),
    (
        "a phase has one exit; combine an event and a time with 'until EVENT or in mode for T'",
        ("serial for 5s until obstacle", "serial until obstacle for 5s"),
    ),
    (
        "'then' needs a behaviour after it: a law (e.g. serial or parallel) or blend",
        ("serial then",),
    ),
    (
        "a behaviour starts with the name of its law: 'serial d0=0.8'",
        ("serial then d0=1", "mode cruise: d0=1"),
    ),
    (
        "a transition is written 'SOURCE -> TARGET when EVENT'",
        ("a -> b", "a -> b obstacle", "a ->"),
    ),
    (
        "'when' needs an event, e.g. 'when obstacle within 0.5'",
        ("a -> b when", "a -> b when 5", "a -> b when priority 1"),
    ),
    (
        "'and', 'or' and 'not' need an event on each side",
        (
            "a -> b when obstacle and",
            "a -> b when obstacle or",
            "a -> b when not",
            "a -> b when (obstacle and)",
            "a -> b when obstacle and or clear",
        ),
    ),
    (
        "unbalanced parentheses in a guard",
        ("a -> b when (obstacle", "a -> b when (obstacle or clear", "a -> b when obstacle)"),
    ),
    (
        "a time event is written 'time >= T' or 'at T'",
        ("a -> b when time", "a -> b when time 5", "a -> b when at"),
    ),
    (
        "'target' is followed by 'lost' or 'found'",
        ("a -> b when target", "a -> b when target 2"),
    ),
    (
        "a waypoint event is written 'waypoint N reached' or 'waypoint last reached'",
        ("a -> b when waypoint", "a -> b when waypoint 2", "a -> b when waypoint reached"),
    ),
    (
        "a time-in-mode event is written 'in mode for T'",
        ("a -> b when in", "a -> b when in mode", "a -> b when in mode 5s"),
    ),
    (
        "a distance after 'within', 'of' or 'hysteresis' is a number, e.g. 0.5m",
        (
            "a -> b when obstacle within",
            "a -> b when clear of",
            "a -> b when obstacle hysteresis",
            "a -> b when converged within",
        ),
    ),
    (
        "blend lists its terms after 'of': 'blend alpha_s=0.5 of avoid, serial'",
        ("blend", "blend alpha_s=0.5", "blend alpha_s=0.5 serial", "blend of"),
    ),
    (
        "the terms of a blend are separated by commas",
        ("blend of avoid serial", "blend of avoid k1=1 parallel"),
    ),
    (
        "a mode is declared 'mode NAME: BEHAVIOUR ...'",
        ("mode", "mode cruise parallel", "mode cruise:", "mode: parallel"),
    ),
    (
        "a named phase is written 'phase NAME: BEHAVIOUR ...'",
        ("phase", "phase cruise parallel", "phase cruise:", "phase: parallel"),
    ),
    (
        "a phase or mode ends with its parameters, 'dwell T', 'final', then 'until' or 'for'",
        (
            "serial final dwell 1s",
            "serial final k=1",
            "serial dwell 1s k=1",
            "mode a: serial final dwell 1s",
        ),
    ),
    (
        "'dwell' needs a duration, e.g. 'dwell 1s'",
        ("serial dwell", "mode a: serial dwell", "serial dwell until obstacle"),
    ),
    (
        "'priority' needs a number, e.g. 'priority 1'",
        ("a -> b when obstacle priority",),
    ),
    (
        "'robot N:' needs what the robot is given, e.g. 'robot 3: k=1', "
        "'robot 3: neighbour range=2' or 'robots 3, 4: profile small'",
        ("robot 3:", "robots 2, 3:", "robots 2..4:"),
    ),
    (
        "robots are listed with commas and ranges, then ':', e.g. 'robots 2, 4..5: k=1'",
        ("robot 3 k=1", "robots 2, 3 k=1", "robots 2..4 k=1"),
    ),
    (
        "'profile' needs a robot profile, e.g. 'robot 3: profile small' or 'profile \"robots/x.yaml\"'",
        ("robot 3: profile", "robots 3, 4: profile 5"),
    ),
    (
        "team takes a robot count and a placement: 'team 4 line spacing=0.8'",
        ("team", "team spacing=1", "team 4 5", "team 4 spacing=1"),
    ),
    (
        "a point is written (x, y) or (x, y, heading)",
        (
            "team at",
            "team at (0)",
            "team at (0, 0",
            "team at 0, 0",
            "team at (0, 0, 0, 0)",
            "team 2 at (0, 0),",
            "serial p=(1, 2",
            "serial p=(",
            "serial p=(a, b)",
        ),
    ),
    (
        "'starts' lists named start poses of the world: 'team starts a, b, c'",
        ("team starts", "team starts a,", "team starts 1"),
    ),
    (
        "follows lists links 'FOLLOWER -> TARGET', e.g. 'follows 3 -> 1, 4 -> 3'",
        (
            "follows",
            "follows 2",
            "follows 2 ->",
            "follows 2 3",
            "follows 2 -> 1,",
            "follows a -> b",
        ),
    ),
    (
        "links lists undirected links 'A-B' or names a graph: 'links 1-2, 2-3, 3-1', "
        "'links ring', 'links complete' or 'links within 2m'",
        ("links", "links 1-2,", "links 1-", "links within", "links ring 5"),
    ),
    (
        "shape lists the desired position of each robot: 'shape at (0, 0), (1, 0), (0.5, 0.8)'",
        ("shape", "shape (0, 0)", "shape at"),
    ),
    (
        "leader takes settings (leader v=0.1 omega=0), 'at T ...', 'waypoints ...', 'avoids' or 'none'",
        ("leader", "leader 0.1"),
    ),
    (
        "'leader at' takes a time and the settings that change then: 'leader at 25s omega=0.02'",
        ("leader at", "leader at 25s", "leader at omega=0.02"),
    ),
    (
        "'leader waypoints' takes points: 'leader waypoints (1, 0), (2, 1) speed=0.1'",
        ("leader waypoints", "leader waypoints speed=0.1", "leader waypoints (1, 0) (2, 1)"),
    ),
    (
        "a sensor or settings section takes name=value settings, e.g. 'neighbour range=3'",
        ("neighbour", "obstacle", "limits", "rates", "switching", "neighbour 3"),
    ),
    (
        "a sensor is written 'sensor NAME = KIND setting=value ...' or 'sensor KIND ...', "
        "e.g. 'sensor gps = position noise=0.05'",
        (
            "sensor",
            "sensor 5",
            "sensor = position",
            "sensor gps =",
            "sensor gps = 5",
            "sensor gps = position 5",
            "sensor position 5",
        ),
    ),
    (
        "this statement takes one value",
        (
            "duration",
            "seed",
            "world",
            "robot",
            "mission",
            "duration 5s 6s",
            "seed 1 2",
            "world a b",
            "robot a b",
            "mission a b",
        ),
    ),
    (
        "dynamics is 'physics' or 'kinematic'",
        ("dynamics", "dynamics 1"),
    ),
    (
        "collisions is 'log' or 'stop'",
        ("collisions", "collisions 1"),
    ),
    (
        "a hop delay is written 'hop delay 0.2s'",
        ("hop", "hop 0.2s", "hop delay"),
    ),
    (
        "'expect' needs a check, e.g. 'expect no collision' or 'expect error < 0.05 after 60s'",
        ("expect", "expect 5", "expect no", "expect no 5", "expect min"),
    ),
    (
        "a comparison needs an operator and a value, e.g. 'expect error < 0.05'",
        (
            "expect error",
            "expect error 0.05",
            "expect lost 0",
            "expect min distance",
            "expect error <",
        ),
    ),
    (
        "'expect mode' is written 'expect mode NAME at T'",
        ("expect mode", "expect mode serial", "expect mode serial 50s", "expect mode serial at"),
    ),
    (
        "'expect converged' is written 'expect converged [within TOL] by T'",
        ("expect converged", "expect converged within 0.1", "expect converged at 5s"),
    ),
    (
        "'of robot' needs a robot number, e.g. 'expect error of robot 3 < 0.05'",
        ("expect error of", "expect error of robot", "expect error of 3 < 1"),
    ),
    (
        "'after' needs a time, e.g. 'after 60s'",
        ("expect error < 0.05 after",),
    ),
    (
        "a sweep is written 'sweep NAME in A..B step S' or 'sweep NAME in V1, V2, ...'",
        ("sweep", "sweep k", "sweep k 1, 2", "sweep k in", "sweep k in 1,", "sweep k = 1"),
    ),
    (
        "a range is written A..B, e.g. 0.2..0.8 step 0.2",
        ("sweep k in 1..", "sweep k in 1.. step 1", "serial k=1..", "sweep k in 1..2 step"),
    ),
    (
        "'seeds' needs a range or a list of seeds, e.g. 'seeds 0..9'",
        ("sweep seeds", "sweep k in 1, seeds"),
    ),
    (
        "a ramp is written 'START -> END over T', e.g. 'beta0 = 80deg -> 0deg over 20s'",
        (
            "serial beta0=80deg ->",
            "serial beta0=80deg -> 0deg",
            "serial beta0=80deg -> over 20s",
            "serial beta0=80deg -> 0deg over",
            "serial beta0=80deg -> 0deg 20s",
        ),
    ),
    (
        "statements end at the end of the line; start the next one on a new line",
        (
            "serial d0=0.8 parallel",
            "duration 5s seed 1",
            "leader avoids v=1",
            "expect no collision 5",
        ),
    ),
)
