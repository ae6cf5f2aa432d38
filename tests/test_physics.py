"""The physics against closed-form flight, an accurate ODE solution, and its own limits."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import tennis2d.physics as physics_module
from tennis2d.physics import (
    CourtConfig,
    PhysicalParams,
    Physics,
    free_flight,
    free_flight_until_contact,
)

COURT = CourtConfig()


def _launch(params, state=(100.0, 300.0, 400.0, 300.0)):
    world = Physics(COURT, params)
    world.place_racket(0, COURT.left_range[0], -COURT.angle_limit)  # out of the ball's way
    world.place_ball(*state)
    return world


def test_free_flight_without_drag_is_the_closed_form_parabola():
    params = PhysicalParams(drag=0.0, wind=0.0)
    x0, y0, vx0, vy0 = 100.0, 300.0, 200.0, 300.0
    world = _launch(params, (x0, y0, vx0, vy0))
    worst = 0.0
    for n in range(1, 16):  # one second, no contact (the ball stays above y = 100 px)
        assert world.step() == []
        t = n * COURT.control_dt
        b = world.ball_state()
        worst = max(
            worst, abs(b.x - (x0 + vx0 * t)), abs(b.y - (y0 + vy0 * t - COURT.gravity * t * t / 2))
        )
    # Leapfrog is exact for constant acceleration: what is left is rounding.
    assert worst < 1e-9


@pytest.mark.parametrize(
    "params",
    [
        PhysicalParams(),
        PhysicalParams(ball_mass=0.0285, wind=8.0),
        PhysicalParams(ball_mass=0.0969, wind=-8.0),
    ],
    ids=["nominal", "light-windy", "heavy-headwind"],
)
def test_free_flight_with_drag_and_wind_matches_an_accurate_ode_solution(params):
    """Thesis eq. 4.2 integrated by scipy (rtol 1e-11) against the simulator over 1 s."""
    x0, y0, vx0, vy0 = 100.0, 300.0, 400.0, 300.0
    world = _launch(params, (x0, y0, vx0, vy0))
    steps = 15

    def rhs(t, s):
        _, _, vx, vy = s
        speed = math.hypot(vx, vy)
        return [
            vx,
            vy,
            (params.wind - params.drag * speed * vx) / params.ball_mass,
            -COURT.gravity - params.drag * speed * vy / params.ball_mass,
        ]

    times = [n * COURT.control_dt for n in range(1, steps + 1)]
    sol = solve_ivp(rhs, (0, times[-1]), [x0, y0, vx0, vy0], t_eval=times, rtol=1e-11, atol=1e-9)
    drift = 0.0
    for n in range(steps):
        world.step()
        b = world.ball_state()
        drift = max(drift, math.hypot(b.x - sol.y[0, n], b.y - sol.y[1, n]))
    assert drift < 0.02  # px over one second of flight (measured ≈ 0.004)
    # Drag and wind visibly matter: without them the ball would be well over 10 px elsewhere.
    no_drag = _launch(params.replace(drag=0.0, wind=0.0), (x0, y0, vx0, vy0))
    for _ in range(steps):
        no_drag.step()
    assert math.hypot(no_drag.ball.position.x - b.x, no_drag.ball.position.y - b.y) > 10.0


def test_free_flight_function_equals_the_simulator_bit_for_bit():
    params = PhysicalParams(ball_mass=0.05, wind=-3.0)
    world = _launch(params)
    b = world.ball_state()
    predicted = free_flight((b.x, b.y, b.vx, b.vy), params, COURT, 12)
    for expected in predicted:
        world.step()
        b = world.ball_state()
        assert (b.x, b.y, b.vx, b.vy) == expected


def _racketless_launch(params, state):
    world = Physics(COURT, params, n_rackets=2)
    world.detach_racket(0)
    world.detach_racket(1)
    world.place_ball(*state)
    return world


def test_flight_until_contact_equals_the_simulator_bit_for_bit():
    """Random launches into floor, net and ceiling: every state before the first contact and
    the contact itself (kind, control step, substep, position) are the simulator's."""
    rng = np.random.default_rng(0)
    kinds = []
    for _ in range(120):
        params = PhysicalParams(ball_mass=rng.uniform(0.03, 0.09), wind=rng.uniform(-8, 8))
        state = (rng.uniform(20, 780), rng.uniform(30, 560), rng.uniform(-600, 600),
                 rng.uniform(-500, 700))  # fmt: skip
        world = _racketless_launch(params, state)
        start = world.ball_values()[:4]
        states, contact = free_flight_until_contact(start, params, COURT, 90)
        simulated, first = [], None
        for step in range(90):
            contacts = world.step()
            if contacts:
                first = (step, contacts[0])
                break
            simulated.append(world.ball_values()[:4])
        assert states == simulated
        assert first is not None and contact is not None
        step, c = first
        assert (contact.kind, contact.step, contact.substep, contact.x, contact.y) == (
            c.kind, step, c.substep, c.x, c.y,
        )  # fmt: skip
        kinds.append(c.kind)
    assert {"floor", "net", "ceiling"} <= set(kinds)


def test_flight_until_contact_stops_where_the_ball_enters_a_keep_out_zone():
    params = PhysicalParams()
    state = (100.0, 400.0, 150.0, 0.0)  # falls onto a zone around y = 90 before the floor
    zone = (50.0, 250.0, 90.0, 94.0)
    states, contact = free_flight_until_contact(state, params, COURT, 90, keep_out=(zone,))
    assert contact is not None and contact.kind == "keep_out"
    assert abs(contact.y - 90.0) <= 94.0 and 50.0 <= contact.x <= 250.0
    assert all(abs(y - 90.0) > 94.0 for _, y, _, _ in states)  # outside at every step's end
    # Without the zone the same flight goes on to the floor through the same states.
    free_states, floor = free_flight_until_contact(state, params, COURT, 90)
    assert free_states[: len(states)] == states and floor.kind == "floor"
    assert floor.step > contact.step


def test_a_detached_racket_touches_nothing_and_changes_nothing_else():
    """The ball flies through a detached racket; the other racket and the ball move exactly
    as in a world where the detached one is still there but out of the ball's way."""

    def rollout(detach):
        world = Physics(COURT, PhysicalParams(), n_rackets=2)
        world.place_racket(0, 150.0, 0.3)
        world.place_racket(1, 600.0, 0.0)  # flat under the ball's path
        world.place_ball(560.0, 300.0, 0.0, -100.0)
        if detach:
            world.detach_racket(1)
        out, kinds = [], []
        for i in range(20):
            world.set_action(0, math.sin(i), math.cos(i))
            world.set_action(1, 0.0, 0.0)
            kinds += [c.kind for c in world.step()]
            out.append((*world.ball_values(), *world.racket_values(0)))
        return out, kinds, world.racket_values(1)

    attached, attached_kinds, _ = rollout(False)
    detached, detached_kinds, frozen = rollout(True)
    assert "racket" in attached_kinds and "racket" not in detached_kinds
    assert detached_kinds[0] == "floor"
    assert [s[5:] for s in detached] == [s[5:] for s in attached]  # racket 0 unaffected
    assert frozen == (600.0, 0.0, 0.0, 0.0)  # the detached racket stays where it was


def test_fast_accessors_give_the_same_rollout_as_the_public_api(monkeypatch):
    def rollout():
        world = Physics(COURT, PhysicalParams(wind=2.0))
        world.place_racket(0, 150.0, math.pi / 2)
        world.place_ball(180.0, 170.0, -50.0, 200.0)
        out = []
        for i in range(25):
            world.set_action(0, math.sin(i), math.cos(i))
            world.step()
            out.append((*world.ball_state(), *world.racket_state(0)))
        return out

    fast = rollout()
    public = {
        "_set_force": lambda b, f: setattr(b, "force", f),
        "_get_position": lambda b: b.position,
        "_get_velocity": lambda b: b.velocity,
        "_get_angle": lambda b: b.angle,
        "_get_angular_velocity": lambda b: b.angular_velocity,
        "_set_velocity": lambda b, v: setattr(b, "velocity", v),
        "_set_angular_velocity": lambda b, w: setattr(b, "angular_velocity", w),
        "_set_max_force": lambda c, f: setattr(c, "max_force", f),
        "_set_rate": lambda c, r: setattr(c, "rate", r),
        "_handle": lambda obj: obj,
    }
    for name, fn in public.items():
        monkeypatch.setattr(physics_module, name, fn)
    assert rollout() == fast


def test_racket_follows_f_over_m_and_t_over_i_below_the_caps():
    world = Physics(COURT)
    world.place_racket(0, 150.0, 0.0)
    world.place_ball(700.0, 500.0, 0.0, 0.0)  # far away
    world.set_action(0, 0.5, 0.25)
    world.step()
    r = world.racket_state(0)
    dt = COURT.control_dt
    assert r.vx == pytest.approx(0.25 * COURT.max_force / COURT.racket_mass * dt, rel=1e-6)
    # Positive torque is clockwise: the angle decreases.
    assert r.angular_velocity == pytest.approx(
        -0.5 * COURT.max_torque / COURT.racket_moment * dt, rel=1e-6
    )
    assert r.x == pytest.approx(150.0 + 0.5 * r.vx * dt, rel=1e-3)


def test_racket_caps_and_limits_hold():
    world = Physics(COURT)
    world.place_racket(0, 150.0, 0.0)
    world.place_ball(700.0, 500.0, 0.0, 0.0)
    for torque, force in ((1.0, 1.0), (-1.0, -1.0)):
        for _ in range(40):
            world.set_action(0, torque, force)
            world.step()
            r = world.racket_state(0)
            assert abs(r.vx) <= COURT.max_speed + 1e-6
            assert abs(r.angular_velocity) <= COURT.max_angular_speed + 1e-6
            assert abs(r.angle) <= COURT.angle_limit + 0.02
            assert COURT.left_range[0] - 0.5 <= r.x <= COURT.left_range[1] + 0.5
        # Pushed to the end of its groove and rotation range.
        end = COURT.left_range[1] if force > 0 else COURT.left_range[0]
        assert r.x == pytest.approx(end, abs=0.5)
        assert abs(r.angle) == pytest.approx(COURT.angle_limit, abs=0.02)


def test_ball_bounce_keeps_the_combined_elasticity():
    params = PhysicalParams(drag=0.0, ball_friction=0.0, floor_friction=0.0)
    world = _launch(params, (200.0, 60.0, 0.0, -500.0))
    speeds = []
    for _ in range(4):
        contacts = world.step()
        speeds.append(world.ball.velocity.y)
        if contacts:
            break
    assert [c.kind for c in contacts] == ["floor"]
    # The upward speed after the bounce: e_ball·e_floor of the impact speed, within a substep
    # of gravity either side.
    impact = math.sqrt(500.0**2 + 2 * COURT.gravity * (60.0 - COURT.ball_radius))
    expected = params.ball_elasticity * params.floor_elasticity * impact
    assert abs(world.ball.velocity.y - expected) < COURT.gravity * COURT.control_dt + 1.0


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("ball_mass", 0.0),
        ("ball_mass", -1.0),
        ("drag", float("nan")),
        ("wind", float("inf")),
        ("ball_elasticity", 1.5),
        ("floor_friction", -0.1),
        ("ball_mass", "heavy"),
    ],
)
def test_bad_physical_parameters_name_the_field_and_range(field, value):
    with pytest.raises(ValueError, match=rf"{field} must be .* in [\[(]"):
        PhysicalParams(**{field: value})


def test_unknown_physical_parameter_lists_the_known_ones():
    with pytest.raises(
        ValueError, match=r"unknown physical parameter\(s\) \['gravity'\]; known: .*ball_mass"
    ):
        PhysicalParams.from_dict({"gravity": 9.8})
    with pytest.raises(ValueError, match="unknown physical parameter"):
        PhysicalParams().replace(mass=1.0)


@pytest.mark.parametrize(
    "changes",
    [
        {"substeps": 0},
        {"ball_radius": -1.0},
        {"net_x": 900.0},
        {"left_range": (300.0, 20.0)},
        {"gravity": float("nan")},
    ],
)
def test_bad_court_config_raises(changes):
    with pytest.raises(ValueError, match="CourtConfig"):
        CourtConfig(**changes)


def test_snapshot_restore_into_a_fresh_world_reproduces_it():
    world = Physics(COURT, PhysicalParams(wind=1.5))
    world.place_racket(0, 120.0, 1.0, 30.0, -2.0)
    world.place_ball(300.0, 250.0, -100.0, 50.0, 3.0)
    copy = Physics(COURT, PhysicalParams(wind=1.5))
    copy.restore(world.snapshot())
    rng = np.random.default_rng(0)
    for _ in range(30):
        a = rng.uniform(-1, 1, 2)
        world.set_action(0, *a)
        copy.set_action(0, *a)
        world.step()
        copy.step()
        assert world.ball_state() == copy.ball_state()
        assert world.racket_state(0) == copy.racket_state(0)
