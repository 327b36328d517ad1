"""Small models shared by the core tests."""

from frog_addon import presets


def short_frog(steps=30):
    """The paper frog with short episodes, for tests that run evolutions."""
    spec = presets.paper_frog()
    spec.environment.episode_steps = steps
    return spec
