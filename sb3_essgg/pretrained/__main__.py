"""``python -m sb3_essgg.pretrained ship | check``."""

from sb3_essgg.pretrained import main
from sb3_essgg.scripts import run_command

run_command(main)
