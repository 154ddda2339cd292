"""The docstring examples of the scenarios and operators modules run."""

import doctest

import pytest

import mpteleop.operators.simulated
import mpteleop.scenarios.path


@pytest.mark.parametrize("module", [mpteleop.scenarios.path, mpteleop.operators.simulated])
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0
