# D* Lite on the knowledge map (unknown = free). tie: order in which equal-cost moves are preferred.
name: dstar
tie: URDL
