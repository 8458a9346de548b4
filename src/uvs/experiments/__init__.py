"""Servo experiments on the geometric simulator: episodes, and the tables the README quotes."""
