"""Forward kinematics: EE1's pose from cable lengths, rigid or elasto-geometric."""

from cdpr.fk.elastic import ElasticFK, elastic_fk
from cdpr.fk.rigid import RigidFK, rigid_fk, select_cables

__all__ = ["ElasticFK", "RigidFK", "elastic_fk", "rigid_fk", "select_cables"]
