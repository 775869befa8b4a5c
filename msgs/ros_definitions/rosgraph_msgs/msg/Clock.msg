# The current simulation time, published on /clock.
builtin_interfaces/Time clock
