"""admittance-bench: NN-enhanced optimal admittance control of robot-environment interaction.

Data flows one way: config -> scene -> environment -> controllers -> loop -> recording and
metrics -> report.
"""

from admittance_bench import gl_backend

# before any module of the package imports MuJoCo or dm_control: headless, an offscreen backend
gl_backend.choose()

__version__ = "0.1.0"
