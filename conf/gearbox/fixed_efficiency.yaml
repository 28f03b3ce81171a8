# The whole gearbox as one efficiency, along the power flow (P/eta driving, P*eta braking)
model: fixed_efficiency
efficiency: 0.97
mass_kg: 0.0
inertia_kgm2: 0.0           # referred to the wheel axle
actuation_j: 0.0            # actuator energy per shift
