"""Bulk arrays: numpy in, the same numpy out, and bad bytes refused."""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import ValidationError

from common.arrays import DTYPES, Array


@pytest.mark.parametrize("dtype", DTYPES)
def test_every_dtype_round_trips_exactly(dtype):
    rng = np.random.default_rng(7)
    a = (rng.random((5, 3)) * 100).astype(dtype)
    el = Array.from_numpy(a).to_element("points")
    back = Array.from_element(el).to_numpy()
    assert back.dtype == np.dtype(dtype)
    np.testing.assert_array_equal(back, a)


def test_shape_and_attributes_are_written_as_the_schema_says():
    el = Array.from_numpy(np.zeros((19840, 3), np.float32)).to_element("points")
    assert el.get("shape") == "19840 3"
    assert el.get("dtype") == "float32"
    assert el.get("encoding") == "base64"


def test_big_endian_input_is_sent_little_endian():
    a = np.arange(4, dtype=">i4")
    model = Array.from_numpy(a)
    assert model.to_numpy().tolist() == [0, 1, 2, 3]
    assert model.to_element("x").text == Array.from_numpy(np.arange(4, dtype="<i4")).data


def test_empty_array():
    a = np.zeros((0, 3), np.float32)
    assert Array.from_element(Array.from_numpy(a).to_element("p")).to_numpy().shape == (0, 3)


def test_text_that_does_not_match_dtype_and_shape_is_refused():
    with pytest.raises(ValidationError, match="need 16"):
        Array(dtype="float32", shape="3 1", data="AAAA")


def test_text_that_is_not_base64_is_refused():
    with pytest.raises(ValidationError, match="not base64"):
        Array(dtype="uint8", shape="3", data="AA*A")


def test_unsupported_dtype_is_refused_by_name():
    with pytest.raises(ValueError, match="complex128 cannot travel"):
        Array.from_numpy(np.zeros(2, np.complex128))
