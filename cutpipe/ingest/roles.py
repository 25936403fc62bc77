"""The roles of the topic map (``[topics]``) and which of them a recording has.

A role's topic must be readable when it is in the recording (its definition
parses, its type is the role's); topics of no role are never read.
"""

from __future__ import annotations

from cutpipe.core.camera import CAMERAS
from cutpipe.core.config import Config
from cutpipe.core.errors import IngestError
from cutpipe.ingest import checks, decode
from cutpipe.ingest.recording import Recording
from cutpipe.ingest.tf import TF_TOPICS, parse_chain

__all__ = ["lookalikes", "present_roles", "role_topics", "type_key"]


def role_topics(config: Config) -> dict[str, str]:
    """Role -> its configured topic (``cam1``/``cam2``: the image topics; a flange pose
    from a frame chain ``tf:<base>-><tool>``: ``/tf``, with ``/tf_static`` beside it)."""
    t = config.topics
    return {
        "wrench": t.wrench,
        "flange_pose": TF_TOPICS[0] if parse_chain(t.flange_pose) else t.flange_pose,
        "joint_states": t.joint_states,
        "arm_damping": t.arm_damping,
        "tool_pose": t.tool_pose,
        "cam1": t.cam1_image,
        "cam2": t.cam2_image,
    }


def type_key(role: str, config: Config) -> str:
    """The key of :data:`~cutpipe.ingest.checks.expected_types` of a role."""
    if role in CAMERAS:
        return f"{role}_image"
    if role == "flange_pose" and parse_chain(config.topics.flange_pose):
        return "flange_pose_tf"
    return role


def present_roles(rec: Recording, config: Config, where: str) -> dict[str, str]:
    """The roles whose topic ``rec`` has, checked: readable, of the role's type, and
    every role of ``[ingest] require`` present.

    Raises
    ------
    IngestError
        A role's topic is in the recording but not readable, or of another type; a
        required role is absent; no role at all is present.
    """
    for role, topic in role_topics(config).items():
        if topic in rec.refused:  # only a topic a role uses must be readable
            key = f"{role}_image" if role in CAMERAS else role
            raise IngestError(f"{topic} in {where}: {rec.refused[topic]}; fix [topics] {key}")
    roles = {r: topic for r, topic in role_topics(config).items() if topic in rec.topics}
    for role, topic in roles.items():
        decode.check_type(rec.topics[topic], type_key(role, config), where)
    missing = [r for r in config.ingest.require if r not in roles]
    if missing or not roles:
        wanted = missing or list(role_topics(config))
        names = ", ".join(f"{role_topics(config)[r]} ({r})" for r in wanted)
        have = ", ".join(sorted(rec.topics)) or "none"
        raise IngestError(f"{where}: topic {names} not in the recording; it has: {have}")
    return roles


def lookalikes(rec: Recording, config: Config, roles: dict[str, str]) -> list[str]:
    """Warnings for absent roles that have a topic of their type under another name
    (renamed, or a damaged topic record)."""
    used = set(roles.values())
    out = []
    for role, topic in role_topics(config).items():
        if role in roles:
            continue
        types = checks.expected_types[type_key(role, config)]
        alike = sorted(t for t, i in rec.topics.items() if i.msgtype in types and t not in used)
        if alike:
            out.append(
                f"{role}: configured topic {topic} is not in the recording, but "
                f"{', '.join(alike)} of its type is (renamed, or a damaged recording?)"
            )
    return out
