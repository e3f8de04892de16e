"""SI <-> JSBSim (English) unit constants. JSBSim values are converted with these, and only
in the JSBSim-facing modules, so that the rest of the package is SI throughout."""

FT_TO_M = 0.3048
M_TO_FT = 1.0 / FT_TO_M
LBF_TO_N = 4.4482216152605
N_TO_LBF = 1.0 / LBF_TO_N
SLUG_TO_KG = 14.59390293720636
KG_TO_SLUG = 1.0 / SLUG_TO_KG
LB_TO_KG = 0.45359237
KG_TO_LB = 1.0 / LB_TO_KG
SLUGFT2_TO_KGM2 = SLUG_TO_KG * FT_TO_M**2
KGM2_TO_SLUGFT2 = 1.0 / SLUGFT2_TO_KGM2
SLUGFT3_TO_KGM3 = SLUG_TO_KG / FT_TO_M**3
KT_TO_MPS = 1852.0 / 3600.0
PSF_TO_PA = LBF_TO_N / FT_TO_M**2
PA_TO_PSF = 1.0 / PSF_TO_PA
SQFT_TO_M2 = FT_TO_M**2
