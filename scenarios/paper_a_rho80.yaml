# Variant of paper_a (not the paper's scenario): the same values except rho, set to the ISA
# density at 80 m that the JSBSim airframe flies in. The law has no integral action, so the
# 0.8 % density bias of the paper's 1.225 becomes a steady tracking offset at the 6-DOF level.
base: paper_a.yaml
name: paper_a_rho80
description: "paper_a with the inverse map told the density of the airframe's air at 80 m (1.2156 kg/m3) instead of the paper's 1.225"
airframe: {rho_kgm3: 1.2156}
