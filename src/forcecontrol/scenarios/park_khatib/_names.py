"""Names shared by the Park & Khatib modules."""

SOURCE = "Park & Khatib 2005"
#: the three contacts, in the order of the paper (1st: link 3; 2nd: table; 3rd: board)
CONTACTS = ("link", "table", "board")
#: k_s,1..3 [N/m]: the stiffnesses "pre-estimated at low contact forces" (§IV-A)
PAPER_STIFFNESS_ESTIMATES_N_PER_M = (6000.0, 6000.0, 3000.0)
