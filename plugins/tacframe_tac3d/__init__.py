"""Tac3D tactile sensors over their UDP stream (shared/specs/TAC3D-UDP.md), and a sender."""
