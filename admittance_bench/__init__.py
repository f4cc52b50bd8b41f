"""admittance-bench: NN-enhanced optimal admittance control of robot-environment interaction.

Data flows one way: config -> scene -> environment -> controllers -> loop -> recording and
metrics -> report.
"""

__version__ = "0.1.0"
