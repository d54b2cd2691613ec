"""Regenerate docs/mujoco_replay.png:  python docs/make_mujoco_figure.py [output]   (needs mujoco, matplotlib)

A rolljax motion replayed in MuJoCo as a kinematic reference (docs/interop.md). rolljax plans a ball of
radius 0.1 m rolling without slip on the ground along a figure eight, with spin about the normal (the
chart-free drive, ``roll_forward`` on implicit surfaces, sampled at MuJoCo's time step). MuJoCo simulates
a free ball of 1 kg on a plane under gravity, held to the plan by a weld to a mocap body that is set to
``rolljax.qpos`` at every step, for two contact stiffnesses (``solref`` time constants 0.02 s, MuJoCo's
default, and 0.004 s). The figure shows the paths, the slip speed MuJoCo's soft contact lets the ball
have (the velocity of the ball's material point at the contact, tangential part) against the rolling
speed, and the penetration and the distance from the plan; the script prints the numbers that
benchmarks/README.md records.
"""

from __future__ import annotations

import pathlib
import sys

import jax

jax.config.update("jax_enable_x64", True)

import jax.numpy as jnp  # noqa: E402
import matplotlib  # noqa: E402

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

import rolljax  # noqa: E402
from rolljax import surfaces  # noqa: E402

RADIUS, DURATION, TIMESTEP = 0.1, 4.0, 0.001
RATE = 2 * np.pi / DURATION  # one figure eight: centre (0.5 sin(RATE t), 0.25 sin(2 RATE t)) in metres
KP, KV = 1e4, 200.0  # the actuators' gains on x and y (N/m, N s/m), for a ball of 1 kg


def omega(t):
    """B's angular velocity in A's coordinates: pure rolling (no spin) along the figure eight."""
    vx, vy = 0.5 * RATE * jnp.cos(RATE * t), 0.5 * RATE * jnp.cos(2 * RATE * t)
    return jnp.stack([-vy / RADIUS, vx / RADIUS, 0.0 * t])  # centre velocity = omega x (r e_z)


def plan() -> rolljax.Motion:
    start = rolljax.AmbientContact(jnp.zeros(3), jnp.array([0.0, 0.0, -RADIUS]), jnp.eye(3))
    steps = round(DURATION / TIMESTEP)
    return rolljax.roll_forward(surfaces.implicit_plane(), surfaces.implicit_sphere(RADIUS), start, omega,
                                DURATION, steps)


def model_xml(timeconst: float) -> str:
    """B on three slides and a ball joint: its qpos is a free joint's, [x, y, z, qw, qx, qy, qz]."""
    joints = "".join(f'<joint name="{n}" type="slide" axis="{a}"/>' for n, a in zip("xyz", ("1 0 0", "0 1 0", "0 0 1")))
    actuators = "".join(f'<position joint="{n}" kp="{KP}"/><velocity joint="{n}" kv="{KV}"/>' for n in "xy")
    return f"""<mujoco>
  <option timestep="{TIMESTEP}" gravity="0 0 -9.81" integrator="implicitfast"/>
  <worldbody>
    <geom name="A" type="plane" size="0 0 1" solref="{timeconst} 1" friction="1 0.005 0.0001"/>
    <body name="B">{joints}<joint name="turn" type="ball"/>
      <geom name="B" type="sphere" size="{RADIUS}" mass="1" solref="{timeconst} 1" friction="1 0.005 0.0001"/>
    </body>
  </worldbody>
  <actuator>{actuators}</actuator>
</mujoco>"""


def replay(motion: rolljax.Motion, timeconst: float) -> dict[str, np.ndarray]:
    """Step MuJoCo with x and y tracking the plan; per step: position, slip, penetration, orientation error."""
    model = mujoco.MjModel.from_xml_string(model_xml(timeconst))
    data = mujoco.MjData(model)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "B")
    qpos = np.asarray(rolljax.qpos(motion))
    rotation, w = np.asarray(motion.rotation), np.asarray(motion.omega)
    origin_velocity = np.cross(w, np.asarray(motion.translation) - np.asarray(motion.point_fixed))
    data.qpos[:] = qpos[0]
    data.qvel[:] = np.concatenate([origin_velocity[0], rotation[0].T @ w[0]])  # MuJoCo: angular in B's frame
    mujoco.mj_forward(model, data)
    out: dict[str, list] = {"position": [], "slip": [], "penetration": [], "error": [], "angle": []}
    velocity = np.zeros(6)
    for k in range(1, qpos.shape[0]):
        # the actuators act on the state at the step's start, t[k - 1]: the plan there is their target
        data.ctrl[:] = [qpos[k - 1, 0], origin_velocity[k - 1, 0], qpos[k - 1, 1], origin_velocity[k - 1, 1]]
        mujoco.mj_step(model, data)
        mujoco.mj_forward(model, data)  # mj_step leaves positions and contacts of the state before the step
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, velocity, 0)  # world frame
        centre = data.xpos[body].copy()
        contact = data.contact[0]
        normal = contact.frame[:3]
        point = velocity[3:] + np.cross(velocity[:3], contact.pos - centre)  # B's material point at the contact
        out["position"].append(centre)
        out["slip"].append(np.linalg.norm(point - np.dot(point, normal) * normal))
        out["penetration"].append(-contact.dist)
        out["error"].append(np.linalg.norm(centre[:2] - qpos[k, :2]))
        relative = data.xmat[body].reshape(3, 3) @ rotation[k].T  # MuJoCo's orientation against the plan's
        out["angle"].append(np.arccos(np.clip((np.trace(relative) - 1) / 2, -1.0, 1.0)))
    return {name: np.array(values) for name, values in out.items()}


def main(out: str) -> str:
    motion = plan()
    time, speed = np.asarray(motion.time)[1:], np.asarray(motion.speed)[1:]
    centre = np.asarray(motion.translation)
    print(f"plan: {len(time)} steps, rolling speed {speed.min():.3f} to {speed.max():.3f} m/s, "
          f"max |slip| in the plan {np.abs(np.asarray(motion.slip)).max():.1e} m/s")
    runs = {tc: replay(motion, tc) for tc in (0.02, 0.004)}
    fig, axes = plt.subplots(1, 3, figsize=(15, 4.2))
    axes[0].plot(centre[:, 0], centre[:, 1], "k-", lw=3, alpha=0.3, label="rolljax plan")
    for (tc, run), color in zip(runs.items(), ("tab:orange", "tab:blue")):
        label = f"MuJoCo, contact solref {tc} s"
        axes[0].plot(run["position"][:, 0], run["position"][:, 1], color=color, lw=1, label=label)
        axes[1].plot(time, 1e3 * run["slip"], color=color, lw=1, label=label)
        axes[2].plot(time, np.degrees(run["angle"]), color=color, lw=1, label=label)
        slip, late = run["slip"], time > 0.2  # after the start's transient
        print(f"solref {tc}: slip after 0.2 s max {1e3 * slip[late].max():.2f} mm/s, mean "
              f"{1e3 * slip[late].mean():.2f} mm/s, mean slip / rolling speed {np.mean(slip[late] / speed[late]):.1e}; "
              f"penetration mean {1e3 * run['penetration'].mean():.3f} mm; tracking error (x, y) max "
              f"{1e3 * run['error'][late].max():.2f} mm; orientation from the plan at the end "
              f"{np.degrees(run['angle'][-1]):.3f} deg, max {np.degrees(run['angle'].max()):.3f} deg")
    axes[0].set(xlabel="x (m)", ylabel="y (m)", title="ball centre", aspect="equal")
    axes[1].plot(time, 1e3 * speed, "k-", lw=1, alpha=0.4, label="rolling speed (plan)")
    axes[1].set(xlabel="t (s)", ylabel="mm/s", yscale="log", title="slip speed at the contact in MuJoCo")
    axes[2].set(xlabel="t (s)", ylabel="degrees", title="MuJoCo's orientation from the plan's")
    for ax in axes:
        ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    return out


if __name__ == "__main__":
    default = pathlib.Path(__file__).with_name("mujoco_replay.png")
    print(main(sys.argv[1] if len(sys.argv) > 1 else str(default)))
