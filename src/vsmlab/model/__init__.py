"""What a mechanism is: spring laws, joints (passive, SEA, VIA), legs and mechanisms, the paper's designs.
"""

from ._designs import (DESIGN_IDS, DesignInfo, DESIGNS, design, design_info, PAPER_GEOMETRIES)
from ._joints import (Joint, Passive, SEA, VIA, joint_from_name, JOINT_KINDS)
from ._mechanism import (Leg, Mechanism, ActuatedCoordinate, symmetric_bases, solutions, parse_solution)
from ._springs import (SpringLaw, SineCubicSpring, LinearSpring, CubicSpring, ExponentialSpring, CallableSpring, MeasuredSpring, paper_spring, spring_from_spec, SPRING_KINDS)

__all__ = ['DESIGN_IDS', 'DesignInfo', 'DESIGNS', 'design', 'design_info', 'PAPER_GEOMETRIES', 'Joint', 'Passive', 'SEA', 'VIA', 'joint_from_name', 'JOINT_KINDS', 'Leg', 'Mechanism', 'ActuatedCoordinate', 'symmetric_bases', 'solutions', 'parse_solution', 'SpringLaw', 'SineCubicSpring', 'LinearSpring', 'CubicSpring', 'ExponentialSpring', 'CallableSpring', 'MeasuredSpring', 'paper_spring', 'spring_from_spec', 'SPRING_KINDS']
