# hal/: interfaces and platform drivers (see README.md). Empty until the
# firmware-loop issue; kept so the layout is the design card's.
