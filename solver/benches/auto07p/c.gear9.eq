e = 'gear9'
unames = {1: 'x0', 2: 'x1'}
parnames = {1: 'mu'}
NDIM=   9, IPS =   1, IRS =   0, ILP =   1
ICP =  [1]
NTST=  20, NCOL=   4, IAD =   3, ISP =   1, ISW = 1, IPLT= 0, NBC= 0, NINT= 0
NMX=  200, NPR=  1000, MXBF=   0, IID =   2, ITMX= 8, ITNW= 5, NWTN= 3, JAC= 0
EPSL= 1e-10, EPSU = 1e-10, EPSS = 1e-8
DS  =  0.01, DSMIN=  1e-8, DSMAX=   0.1, IADS=   1
NPAR=   1, THL =  {}, THU =  {}
STOP = ['HB1']
UZSTOP = {'mu': 0.5}
