"""Variants of the arm's controller description (two_link_arm.toml) that the tests compare with it."""
from user_plants.loop import HERE

DESCRIPTION = HERE / "two_link_arm.toml"


def set_keys(text, **values):
    """``text`` with each ``key = value`` line of ``values`` replaced (the first line starting with ``key = ``)."""
    for key, value in values.items():
        start = text.index(f"\n{key} = ") + 1
        text = text[:start] + f"{key} = {value}" + text[text.index("\n", start):]
    return text


def without_transform(text):
    start = text.index("command_transform")
    return text[:start] + text[text.index("\n", start) + 1:]


def paper_design():
    """No transform and the constants the theorem seems to ask: b at B's true lambda_min (0.09 rad/s2.N.m),
    delta_mu = Delta = eps_mu = 0.015, Phi = 0.05, lambda = 5, the robust terms at 0.2."""
    return set_keys(without_transform(DESCRIPTION.read_text()), **{
        "lambda": "[5.0, 5.0]", "delta_mu": "0.015", "Delta": "0.015", "b": "0.09", "eps_mu": "0.015",
        "Phi": "0.05", "mu_initial": "1.0", "sigma_v": "0.2", "sigma_f": "0.2"})
