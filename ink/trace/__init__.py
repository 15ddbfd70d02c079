"""Traces: the message types (:mod:`ink.trace.messages`, what the agent loop emits) and their MCAP
files (:mod:`ink.trace.mcap_io`, writer and reader). The agent imports only the messages."""

from ink.trace.mcap_io import STEP_NS, Trace, TraceError, TraceRecord, TraceWriter, read_trace
from ink.trace.messages import (BY_CHANNEL, MESSAGE_TYPES, SCHEMA_VERSION, EpisodeMsg, KnowledgeUpdate, MonitorEvent,
                                Subgoal, WorldMsg, json_schema)

__all__ = ["BY_CHANNEL", "MESSAGE_TYPES", "SCHEMA_VERSION", "STEP_NS", "EpisodeMsg", "KnowledgeUpdate",
           "MonitorEvent", "Subgoal", "Trace", "TraceError", "TraceRecord", "TraceWriter", "WorldMsg", "json_schema",
           "read_trace"]
