from setuptools import find_packages, setup

package_name = 'whip_optimizer'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='Whip project maintainers',
    maintainer_email='maintainers@whip-project.org',
    description=(
        'The optimiser node: its optimise, campaign and strike action servers (thin '
        'shells over whip_search and whip_strike) and the episodes it runs over the nodes.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'optimiser_node = whip_optimizer:main',
        ],
    },
)
