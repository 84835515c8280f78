"""Two sets of shared policies on the same grid cells: `seeds_cmp.py A.json.gz 0,1,2 B.json.gz 0,1,2` prints, per
set, opposition and team size, each set's mean flow time (mean and std over its policies) beside frontier's
and nearest's, leaving out the cells where a learned adversary plays (they differ between the two). A path
ending in `.gz` is read through gzip (the committed grids are compressed)."""
import gzip,json,sys,collections,statistics as st
def load(path, pols):
    r=json.load(gzip.open(path,'rt') if path.endswith('.gz') else open(path)); cells=r['cells']; acc=collections.defaultdict(list)
    for row in r['rows']:
        c=cells[row['cell']]
        if c['opposition']=='learned': continue
        ft=[3000 if x is None else x for x in row['flow_times']]
        if row['searcher']=='shared':
            if row['policy'] not in pols: continue
            who=('shared',row['policy'])
        elif row['searcher'] in ('frontier','nearest'): who=(row['searcher'],None)
        else: continue
        for key in [('set',c['set']),('opp',f"{c['adversaries']}x{c['opposition']}"),('team',str(c['searchers'])),('all','')]:
            acc[key+who]+=ft
    return acc
A=sys.argv[1]; pa=[int(x) for x in sys.argv[2].split(',')]; B=sys.argv[3]; pb=[int(x) for x in sys.argv[4].split(',')]
a=load(A,pa); b=load(B,pb)
def ms(d,k,pols):
    v=[sum(d[k+('shared',p)])/len(d[k+('shared',p)]) for p in pols]
    return st.mean(v), (st.stdev(v) if len(v)>1 else 0)
keys=sorted({k[:2] for k in a})
print(f"{'group':20} {'A mean±std':>15} {'B mean±std':>15} {'frontier':>9} {'nearest':>9}")
for k in keys:
    ma,sa=ms(a,k,pa); mb,sb=ms(b,k,pb)
    f=a[k+('frontier',None)]; n=a[k+('nearest',None)]
    print(f"{k[0]+' '+k[1]:20} {ma:9.1f}±{sa:5.1f} {mb:9.1f}±{sb:5.1f} {sum(f)/len(f):9.1f} {sum(n)/len(n):9.1f}")
