"""The aSLIP walking layer (seed Sec. III): model, hybrid simulator, trajectory optimization, walking."""
