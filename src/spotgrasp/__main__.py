"""`python -m spotgrasp` runs the command line."""

from spotgrasp.cli import app

app(prog_name="spotgrasp")
