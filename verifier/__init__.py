"""Model-in-the-loop verification of a self-balancing two-wheeled robot.

Pipeline: vehicle -> model -> design -> fmus (build) -> system (SSP) -> master -> log (MCAP)
-> requirements -> report.
"""

__version__ = "0.1.0"
