"""The controller test bench (``flapfoil controller test``): a battery of cases run for the controller under test
and the laws it is compared with on the same waves, per-case metrics and pass/fail criteria, the controller's
own frequency response and FMI interface, and the report (docs/controller_testing.md)."""
