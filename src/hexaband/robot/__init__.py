"""The robot model: robot file, kinematics, band transmission and reachability."""

from .config import RobotConfig, load_config
from .model import Conditioning, ForwardResult, Robot, default_robot_path, load_robot, robot_from_dict
from .reachability import CONSTRAINTS, CheckResult
from .sampling import sample_poses
from .transmission import LEVELS, BandState, Transmission

__all__ = ["Robot", "RobotConfig", "ForwardResult", "Conditioning", "CheckResult", "Transmission", "BandState",
           "LEVELS", "CONSTRAINTS", "sample_poses", "load_robot", "load_config", "robot_from_dict", "default_robot_path"]
