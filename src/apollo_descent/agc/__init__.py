"""The emulated Apollo Guidance Computer (Block II) running the flown Luminary ropes: see docs/agc.md.

Modules: rope (loading and checks), cpu (the compiled interpreter), dsky (display and keys),
computer (the Python face). Nothing heavy is imported here.
"""
