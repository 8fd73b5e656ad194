"""Names shared by the Park & Khatib modules."""

SOURCE = "Park & Khatib 2005"
#: the three contacts, in the order of the paper (1st: link 3; 2nd: table; 3rd: board)
CONTACTS = ("link", "table", "board")
