# tests for sched
