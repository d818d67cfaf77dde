import pytest

from benchharness import instances
from benchharness.errors import InvalidParameter, UnknownFamily

ORDER = ["gaussian", "bernoulli", "partial_dct", "array_imaging", "certified",
         "certified_lasso", "sparco", "from_file"]


def test_families_in_registry_order():
    assert instances.available() == ORDER


@pytest.mark.parametrize("name", ORDER)
def test_each_family_is_a_documented_keyword_only_builder(name):
    fam = instances.get(name)
    assert fam.name == name
    assert fam.summary and not fam.summary.startswith(" ")
    assert "seed" not in fam.params and "beta" not in fam.params
    with pytest.raises(InvalidParameter, match=f"family '{name}' has no parameter 'bogus'"):
        instances.make(name, bogus=1)


@pytest.mark.parametrize("name", ["gaussian", "bernoulli", "partial_dct", "certified",
                                  "certified_lasso"])
def test_random_families_use_m_n_k(name):
    params = instances.get(name).params
    assert list(params)[:3] == ["m", "n", "k"]


def test_unknown_family_lists_the_available_ones():
    with pytest.raises(UnknownFamily, match="available: gaussian, bernoulli, partial_dct"):
        instances.make("toeplitz")
