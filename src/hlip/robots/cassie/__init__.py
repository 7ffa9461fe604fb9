"""Cassie in MuJoCo: model loading, observation, outputs, CLF-QP controller and walking runs."""

from hlip.robots.cassie.model import load_model

__all__ = ["load_model"]
