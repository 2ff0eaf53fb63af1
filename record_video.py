"""rl-zoo video recording for ESSGG-v0: ``python record_video.py --algo a2c --env ESSGG-v0 -f logs
-n 200 -o videos`` (the zoo's ``rl_zoo3.record_video``; see :mod:`sb3_essgg.zoo.cli`)."""

from sb3_essgg.scripts import run_command
from sb3_essgg.zoo.cli import record_video_main as main

if __name__ == "__main__":
    run_command(main)
