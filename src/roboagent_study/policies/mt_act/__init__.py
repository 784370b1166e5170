"""MT-ACT (RoboAgent's multi-task action-chunking transformer): config and model."""

from roboagent_study.policies.mt_act.config import MTACTConfig
from roboagent_study.policies.mt_act.modeling import MTACT, MTACTPolicy

__all__ = ["MTACT", "MTACTConfig", "MTACTPolicy"]
