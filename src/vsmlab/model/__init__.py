"""What a mechanism is: spring laws, joints (passive, SEA, VIA), legs and mechanisms, the paper's designs.
"""

from ._designs import (DEFAULT_GEOMETRY, DEFAULT_RESOLUTION, DESIGN_ALIASES, DESIGN_IDS, DESIGNS, PAPER_GEOMETRIES,
                       DesignInfo, design, design_info)
from ._joints import (Joint, Passive, SEA, VIA, joint_from_name, JOINT_KINDS)
from ._mechanism import (Leg, Mechanism, ActuatedCoordinate, Platform, radial_attachments, symmetric_bases, solutions,
                         parse_solution)
from ._closed_form_springs import (CallableSpring, CubicSpring, ExponentialSpring, LinearSpring, SineCubicSpring,
                                  paper_spring)
from ._measured_spring import MeasuredSpring
from ._spring_fit import FIT_KINDS, SpringFit, fit_spring
from ._scaling import scaled_mechanism
from ._spring_kinds import SPRING_KINDS, spring_from_spec
from ._spring_law import SpringLaw
from ._spring_tables import TorqueStiffnessTable, UniformHermite
from ._spring_validation import check_spring_parameters, is_stiffening, validate_spring_law

__all__ = ['DEFAULT_GEOMETRY', 'DEFAULT_RESOLUTION', 'DESIGN_IDS', 'DESIGN_ALIASES', 'DesignInfo', 'DESIGNS', 'design', 'design_info', 'PAPER_GEOMETRIES', 'Joint', 'Passive', 'SEA', 'VIA', 'joint_from_name', 'JOINT_KINDS', 'Leg', 'Mechanism', 'ActuatedCoordinate', 'Platform', 'radial_attachments', 'symmetric_bases', 'solutions', 'parse_solution', 'SpringLaw', 'scaled_mechanism', 'TorqueStiffnessTable', 'UniformHermite', 'check_spring_parameters', 'is_stiffening', 'validate_spring_law', 'SineCubicSpring', 'LinearSpring', 'CubicSpring', 'ExponentialSpring', 'CallableSpring', 'MeasuredSpring', 'FIT_KINDS', 'SpringFit', 'fit_spring', 'paper_spring', 'spring_from_spec', 'SPRING_KINDS']
