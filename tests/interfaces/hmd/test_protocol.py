"""The message codecs, the client-message parser and air-tap picking."""

from __future__ import annotations

import numpy as np
import pytest

from interfaces.hmd import HmdProtocolError, parse_client_message, pick_on_ray
from interfaces.hmd.protocol import decode_f32, decode_mask, encode_f32, encode_mask


def test_float32_and_mask_codecs_round_trip():
    rng = np.random.default_rng(0)
    x = rng.normal(size=(17, 3))
    np.testing.assert_array_equal(decode_f32(encode_f32(x), (17, 3)), x.astype(np.float32))
    m = rng.random(13) < 0.5
    np.testing.assert_array_equal(decode_mask(encode_mask(m), 13), m)
    # bit i of byte i // 8, least significant first
    assert (
        encode_mask([True, False, False, False, False, False, False, False, False, True]) == "AQI="
    )


def test_a_wrong_length_array_is_a_bad_message():
    with pytest.raises(HmdProtocolError, match=r"array of shape \(4, 3\) needs 12 values; got 6"):
        decode_f32(encode_f32(np.zeros((2, 3))), (4, 3))


def test_a_pick_ray_is_parsed_with_a_unit_direction():
    msg = parse_client_message(
        '{"type": "pick_ray", "id": 7, "origin": [0, 0, 1], "direction": [0, 0, -2]}'
    )
    assert msg.type == "pick_ray" and msg.id == 7
    np.testing.assert_array_equal(msg.fields["direction"], [0, 0, -1])


def test_a_crop_rect_needs_a_whole_camera():
    with pytest.raises(
        HmdProtocolError, match=r"crop_rect.camera.width must be a positive integer; got 0"
    ):
        parse_client_message(
            '{"type": "crop_rect", "rect": [0, 0, 1, 1], "camera": {"K": [[1,0,0],[0,1,0],[0,0,1]], '
            '"T_world_camera": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]], "width": 0, "height": 5}}'
        )


def test_the_ray_picks_the_front_surface_not_a_point_behind_it_nearer_the_ray():
    g = np.linspace(-0.1, 0.1, 21)
    X, Y = np.meshgrid(g, g)
    near = np.column_stack([X.ravel() + 0.002, Y.ravel() + 0.002, np.full(X.size, 0.5)])
    far = np.array([[0.0, 0.0, 0.0]])  # exactly on the ray, but behind the near sheet
    pts = np.vstack([far, near])
    pick = pick_on_ray(pts, [0, 0, 1.0], [0, 0, -1.0], radius_deg=2.0)
    assert pick.index != 0
    np.testing.assert_allclose(pts[pick.index], [0.002, 0.002, 0.5])
    # the angle is the hand computation atan(|offset| / depth)
    assert pick.angle_deg == pytest.approx(np.degrees(np.arctan(0.002 * np.sqrt(2) / 0.5)))
    alone = pick_on_ray(far, [0, 0, 1.0], [0, 0, -1.0], radius_deg=2.0)
    assert alone.index == 0 and alone.angle_deg == pytest.approx(0.0, abs=1e-6)


def test_nothing_inside_the_cone_reports_the_nearest_angle():
    pick = pick_on_ray([[0.1, 0.0, 0.0]], [0, 0, 1.0], [0, 0, -1.0], radius_deg=2.0)
    assert pick.index is None
    assert pick.nearest_angle_deg == pytest.approx(np.degrees(np.arctan(0.1)))
