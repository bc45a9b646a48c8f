"""PyBullet simulation plugin for tacframe: every driver kind on real physics."""
