"""SiteChain (numba FK + site Jacobian) and point_jacobian against MuJoCo's own kinematics.

Ground truth: ``mj_kinematics`` (site pose) and ``mj_jacSite`` (Jacobian) on an MjData, for the
project's Baxter and for a small hand-written chain with a slide joint, an off-centre hinge and
rotated bodies and site.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from admittance_bench.assets import scene_path
from admittance_bench.env.sim import load_model
from admittance_bench.errors import ConfigError
from admittance_bench.kinematics.chain import SiteChain, point_jacobian
from admittance_bench.robot import RIGHT_ARM

TOL = 1e-12

# a slide, an off-centre hinge in a rotated body, a hinge off the site's chain, a rotated site
CHAIN_XML = """
<mujoco>
  <worldbody>
    <body name="cart" pos="0.1 -0.2 0.3" quat="0.9 0.1 -0.3 0.2">
      <joint name="slide" type="slide" axis="0.3 -0.5 0.8" range="-0.4 0.4"/>
      <geom type="box" size="0.05 0.05 0.05" mass="1"/>
      <body name="link" pos="0.2 0.05 -0.1" quat="0.7 -0.2 0.5 0.4">
        <joint name="hinge" axis="0.2 0.9 -0.3" pos="0.05 -0.07 0.11" range="-2 2"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02" mass="1"/>
        <body name="tip" pos="0.3 0 0" quat="0.8 0.3 0.4 -0.1">
          <joint name="wrist" axis="1 0 0" pos="0.01 0.02 0" range="-3 3"/>
          <geom type="sphere" size="0.02" mass="0.5"/>
          <site name="tool" pos="0.04 -0.03 0.06" quat="0.6 0.2 -0.5 0.3"/>
        </body>
      </body>
    </body>
    <body name="other" pos="1 0 0">
      <joint name="other" axis="0 0 1"/>
      <geom type="sphere" size="0.05" mass="1"/>
    </body>
  </worldbody>
</mujoco>
"""


def baxter() -> mujoco.MjModel:
    return load_model(scene_path("scene_contact.xml"))


def random_qpos(model: mujoco.MjModel, rng: np.random.Generator, n: int) -> np.ndarray:
    """(n, nq): qpos0 with every limited hinge/slide joint uniform in its range."""
    qpos = np.tile(model.qpos0, (n, 1))
    for j in range(model.njnt):
        if model.jnt_limited[j] and model.jnt_type[j] in (2, 3):  # slide, hinge
            lo, hi = model.jnt_range[j]
            qpos[:, model.jnt_qposadr[j]] = rng.uniform(lo, hi, n)
    return qpos


def mujoco_truth(model, site, joints, qpos):
    """mj_kinematics + mj_jacSite per row: pos (B, 3), xmat (B, 3, 3), jacp, jacr (B, 3, n)."""
    sid = model.site(site).id
    dofs = [model.joint(name).dofadr[0] for name in joints]
    data = mujoco.MjData(model)
    out = []
    for row in qpos:
        data.qpos[:] = row
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jacp, jacr, sid)
        out.append(
            (data.site_xpos[sid].copy(), data.site_xmat[sid].reshape(3, 3).copy(),
             jacp[:, dofs], jacr[:, dofs])
        )  # fmt: skip
    return [np.stack(parts) for parts in zip(*out, strict=True)]


def assert_matches(chain_out, truth) -> None:
    for got, want, what in zip(chain_out, truth, ("pos", "xmat", "jacp", "jacr"), strict=True):
        np.testing.assert_allclose(got, want, rtol=0, atol=TOL, err_msg=what)


def test_baxter_hand_pose_and_jacobian_match_mujoco() -> None:
    model = baxter()
    joints = [*RIGHT_ARM, "left_s0"]  # left_s0 is off the right hand's chain: zero column
    chain = SiteChain(model, "right_hand", joints)
    qpos = random_qpos(model, np.random.default_rng(0), 40)
    out = chain.solve(qpos)
    assert_matches(out, mujoco_truth(model, "right_hand", joints, qpos))
    assert np.all(out[2][:, :, -1] == 0) and np.all(out[3][:, :, -1] == 0)


def test_baxter_hand_pose_is_bit_identical_to_mj_kinematics() -> None:
    # the chain repeats the operation order of mj_kinematics in MuJoCo 4.0.1, the pinned version
    model = baxter()
    chain = SiteChain(model, "right_hand", RIGHT_ARM)
    qpos = random_qpos(model, np.random.default_rng(1), 40)
    pos, xmat, _, _ = chain.solve(qpos)
    truth = mujoco_truth(model, "right_hand", RIGHT_ARM, qpos)
    np.testing.assert_array_equal(pos, truth[0])
    np.testing.assert_array_equal(xmat, truth[1])


def test_slide_and_off_centre_hinge_chain_matches_mujoco() -> None:
    model = mujoco.MjModel.from_xml_string(CHAIN_XML)
    joints = ["hinge", "other", "slide", "wrist"]
    chain = SiteChain(model, "tool", joints)
    assert len(chain.path) == 3
    qpos = random_qpos(model, np.random.default_rng(2), 30)
    qpos[:, model.joint("other").qposadr[0]] = 0.3
    out = chain.solve(qpos)
    assert_matches(out, mujoco_truth(model, "tool", joints, qpos))
    assert np.all(out[2][:, :, 1] == 0) and np.all(out[3][:, :, 2] == 0)  # off chain; slide jacr
    # the site quaternion is the orientation of xmat
    for quat, xmat in zip(chain.quat, out[1], strict=True):
        mat = np.empty(9)
        mujoco.mju_quat2Mat(mat, quat)
        np.testing.assert_allclose(mat.reshape(3, 3), xmat, atol=TOL)


def test_active_coordinates_replace_qpos_and_rows_are_independent() -> None:
    model = baxter()
    chain = SiteChain(model, "right_hand", ["right_e1", "right_s1"])
    qpos = random_qpos(model, np.random.default_rng(3), 6)
    active = np.random.default_rng(4).uniform(0.1, 1.0, (6, 2))
    pos, xmat, jacp, jacr = (a.copy() for a in chain.solve(qpos, active))
    written = qpos.copy()
    written[:, chain.active_adr] = active
    assert not np.array_equal(qpos, written)  # solve did not write qpos
    for got, want in zip((pos, xmat, jacp, jacr), chain.solve(written), strict=True):
        np.testing.assert_array_equal(got, want)
    for b in range(6):  # a batch row has the bits of the same configuration alone
        alone = chain.solve(written[b : b + 1])
        for got, want in zip((pos, xmat, jacp, jacr), alone, strict=True):
            np.testing.assert_array_equal(got[b : b + 1], want)


def test_point_jacobian_from_derived_fields_matches_mj_jac_site() -> None:
    model = mujoco.MjModel.from_xml_string(CHAIN_XML)
    data = mujoco.MjData(model)
    sid = model.site("tool").id
    names = ["slide", "hinge", "wrist"]
    jnt = np.array([model.joint(n).id for n in names])
    slide = model.jnt_type[jnt] == mujoco.mjtJoint.mjJNT_SLIDE
    for row in random_qpos(model, np.random.default_rng(5), 10):
        data.qpos[:] = row
        mujoco.mj_forward(model, data)
        jacp = np.zeros((3, model.nv))
        mujoco.mj_jacSite(model, data, jacp, None, sid)
        got = point_jacobian(data.xaxis, data.xanchor, data.site_xpos, sid, jnt, slide)
        want = jacp[:, [model.joint(n).dofadr[0] for n in names]]
        np.testing.assert_allclose(got, want, rtol=0, atol=TOL)
        batch = point_jacobian(  # a batch of two rows, the second this configuration
            np.stack([data.xaxis * 0.5, data.xaxis]), np.stack([data.xanchor, data.xanchor]),
            np.stack([data.site_xpos, data.site_xpos]), sid, jnt, slide,
        )  # fmt: skip
        np.testing.assert_array_equal(batch[1], got)


@pytest.mark.parametrize(
    ("xml", "match"),
    [
        ('<body name="b" pos="0 0 1"><joint name="ball" type="ball"/>', "'ball' on its chain"),
        ('<body name="b" pos="0 0 1"><freejoint name="free"/>', "'free' on its chain"),
        (
            '<body name="b" pos="0 0 1" mocap="true">',
            "^body='b' is invalid: allowed is a chain without mocap bodies",
        ),
    ],
)
def test_unsupported_chain_raises(xml: str, match: str) -> None:
    model = mujoco.MjModel.from_xml_string(
        f"""<mujoco><worldbody>{xml}
            <geom type="sphere" size="0.1" mass="1"/>
            <body name="c" pos="0.2 0 0"><joint name="h" axis="0 0 1"/>
              <geom type="sphere" size="0.1" mass="1"/><site name="s"/></body>
          </body></worldbody></mujoco>"""
    )
    with pytest.raises(ConfigError, match=match) as err:
        SiteChain(model, "s", ["h"])
    assert "\n" not in str(err.value)


def test_bad_site_and_shapes_raise() -> None:
    model = mujoco.MjModel.from_xml_string(CHAIN_XML)
    with pytest.raises(ConfigError, match="^site='nope' is invalid: allowed is a site"):
        SiteChain(model, "nope", ["hinge"])
    chain = SiteChain(model, "tool", ["hinge"])
    with pytest.raises(ConfigError, match=r"^qpos.shape=\(2, \d+\) is invalid: allowed is \(B,"):
        chain.solve(np.zeros((2, model.nq + 1)))
    with pytest.raises(ConfigError, match=r"^active.shape=\(2, 2\) is invalid: allowed"):
        chain.solve(np.zeros((2, model.nq)), np.zeros((2, 2)))


def test_a_site_on_the_world_body_is_where_mujoco_puts_it() -> None:
    model = mujoco.MjModel.from_xml_string(
        """<mujoco><worldbody><site name="w" pos="0.1 0.2 0.3" euler="0.3 0.2 0.1"/>
             <body name="b"><joint name="h" axis="0 0 1"/><geom size="0.1" mass="1"/></body>
           </worldbody></mujoco>"""
    )
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    pos, xmat, jacp, _ = SiteChain(model, "w", ["h"]).solve(np.zeros((2, model.nq)))
    np.testing.assert_allclose(pos, np.tile(data.site_xpos[0], (2, 1)), rtol=0, atol=1e-15)
    np.testing.assert_allclose(xmat[1].ravel(), data.site_xmat[0], rtol=0, atol=1e-15)
    assert np.all(jacp == 0.0)  # the hinge is not on the world site's chain
