"""Learning wing: DDPG (`rl.learning.ddpg`), the trainer's configuration (`config`), loop
(`trainer`) and run folder (`run_dir`), evaluation with gait metrics (`evaluation`), the
four-model experiment (`experiment`) and the virtual-gravity baseline in MuJoCo (`baselines`).
It imports the simulation wing (`rl.envs`) and never the faces."""
